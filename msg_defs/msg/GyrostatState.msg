# State of the gyrostat (eq. 1): x = [q, w, r].

std_msgs/Header header          # stamp: simulation time; frame_id: the body frame

# Orientation of the body frame w.r.t. ECI, scalar-last (x, y, z, w) as the paper (eq. 5).
geometry_msgs/Quaternion orientation

# Body angular velocity [rad/s], body axes.
geometry_msgs/Vector3 angular_velocity

# Angular momentum of each of the four rotors about its axis [N m s].
float64[4] rotor_momentum

# Control step this state belongs to (0 = initial state); the answering RotorTorque carries the same.
uint64 step

# Time from the start of the reference [s] (the same instant as header.stamp, without the epoch).
float64 time_from_start
