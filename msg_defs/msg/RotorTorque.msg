# Rotor torque command (u, eq. 2) answering one GyrostatState.
#
# header.stamp is the stamp of the GyrostatState it answers (simulated time); header.frame_id is the body
# frame: each torque acts about its rotor's spin axis, fixed in the body. SI units.

std_msgs/Header header

# Torque of each rotor about its axis [N m], applied over the next control step (zero-order hold).
# Rotors 0..3 as in GyrostatState.rotor_momentum (the plant's wheel_names, default rw1..rw4).
float64[4] torque

# The feed-forward part of torque [N m] (the reference's FOH input at this step), for logging.
float64[4] feedforward

# Which reference the gains that computed it belong to, and the plant run and step it answers: the plant
# applies a command only when all three match its current run.
string reference_id
string run_id
uint64 step

# How long to hold it [s]: the tracker's control step (the plant advances by exactly this in lock-step).
float64 duration

# True when any rotor command was clipped at u_max.
bool saturated
