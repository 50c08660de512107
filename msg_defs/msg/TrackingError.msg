# Tracking error of the plant state w.r.t. the reference at one control step (eqs. 72-75, 77).

std_msgs/Header header
uint64 step

# Attitude error as the axis-angle vector phi = h(q_bar^+ q) [rad] (eq. 77).
geometry_msgs/Vector3 attitude_error

# ||q_bar^+ q - q_I||_2, the attitude-error measure of Tables 4-5 (eq. 72).
float64 quaternion_error

# Body-rate error w - w_bar [rad/s].
geometry_msgs/Vector3 rate_error
