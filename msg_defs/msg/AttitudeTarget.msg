# One desired attitude sample of a pointing schedule: a term of the objective (17), or a pair of
# constraints (25)-(26) in the constraint form.

# Time from the schedule start [s].
float64 time_from_start

# Desired orientation of the body frame w.r.t. the inertial (ECI) frame. geometry_msgs/Quaternion is
# (x, y, z, w): the vector part first and the scalar last, exactly the convention of the paper (eq. 5).
geometry_msgs/Quaternion orientation

# Desired body angular velocity [rad/s], components in body axes.
geometry_msgs/Vector3 angular_velocity

# Whether the rate term gamma * ||w(t_k) - w_bar(t_k)|| (17) / the bound (26) applies at this sample.
bool rate_constrained

# Whether this sample is an observation instant (the LQR scales its weights there, eq. 82).
bool observation

# Free-form label, e.g. "region-3/point-17".
string label
