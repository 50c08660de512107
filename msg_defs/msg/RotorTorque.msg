# Rotor torque command (u, eq. 2) answering one GyrostatState.

std_msgs/Header header

# Torque of each rotor about its axis [N m], applied over the next control step (zero-order hold).
float64[4] torque

# The feed-forward part of torque [N m] (the reference's FOH input at this step), for logging.
float64[4] feedforward

# The step index of the GyrostatState this command answers.
uint64 step

# How long to hold it [s]: the tracker's control step k (the plant advances by exactly this in lock-step).
float64 duration

# True when any rotor command was clipped at u_max.
bool saturated
