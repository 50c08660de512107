# Tracking error of the plant state w.r.t. the reference at one control step (eqs. 72-75, 77).
#
# header.stamp is the stamp of the GyrostatState it was computed from (simulated time); header.frame_id is
# the body frame: both error vectors are body-frame components. Quaternions scalar-last. SI units.

std_msgs/Header header
string reference_id
string run_id
uint64 step

# Attitude error as the axis-angle vector phi = h(q_bar^+ q) [rad] (eq. 77), body frame.
geometry_msgs/Vector3 attitude_error

# ||q_bar^+ q - q_I||_2, the attitude-error measure of Tables 4-5 (eq. 72) [-].
float64 quaternion_error

# Body-rate error w - w_bar [rad/s], body frame.
geometry_msgs/Vector3 rate_error
