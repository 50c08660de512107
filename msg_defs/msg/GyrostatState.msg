# State of the gyrostat (eq. 1): x = [q, w, r] at one control step of one plant run.
#
# Frames (REP 103/105 style, as nav_msgs/Odometry): header.frame_id is the frame the orientation is
# expressed in, the inertial frame "eci"; child_frame_id is the body frame whose attitude it is (plant
# parameter body_frame, default "body"). Rates are body-frame components; rotor momenta are about each
# rotor's spin axis (fixed in the body). SI units.

std_msgs/Header header          # stamp: the plant's simulated time (the one time base, /clock); frame_id: eci
string child_frame_id           # the body frame, e.g. "body"

# Orientation of the body frame w.r.t. ECI (rotates body vectors into eci), scalar-last (x, y, z, w) as
# the paper (eq. 5) and geometry_msgs/Quaternion; unit norm.
geometry_msgs/Quaternion orientation

# Body angular velocity w.r.t. ECI [rad/s], body-frame components.
geometry_msgs/Vector3 angular_velocity

# Angular momentum of each of the four rotors about its spin axis [N m s]. Rotors 0..3 are the columns of
# the spacecraft's A_r, named by the plant's wheel_names parameter (default rw1..rw4, on /diagnostics).
float64[4] rotor_momentum

# The reference trajectory this plant run follows (ReferenceTrajectory.reference_id) and the run itself:
# a plant starts a new run id for each new reference and after each restart; steps are unique in a run.
string reference_id
string run_id

# Control step of the run (0 = initial state); the answering RotorTorque and TrackingError carry the same.
uint64 step

# Time since the run started [s] (header.stamp minus the run's start time).
float64 time_from_start
