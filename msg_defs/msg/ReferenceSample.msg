# One sample of the reference the tracker follows, at the control step of one answered GyrostatState:
# the reference on the tracker's step grid (what its gains were designed about, TrackerGains.x_ref[k] and
# u_ff[k]; eqs. 41, 77-83), so that the reference can be plotted against the state by time.
#
# header.stamp is the stamp of the GyrostatState it answers (simulated time); header.frame_id is eci, the
# frame the orientation is expressed in. Rates are body-frame components. Quaternion scalar-last. SI units.
# Rotor arrays are indexed 0..3 as the spacecraft's rotors (columns of A_r), named by the plant's
# wheel_names parameter (default rw1, rw2, rw3, rw4; on the plant's /diagnostics).

std_msgs/Header header

# The reference (ReferenceTrajectory.reference_id) and the plant run and step the answered state belongs to.
string reference_id
string run_id
uint64 step

# Time of the step from the reference's start [s] (the answered state's time_from_start).
float64 time_from_start

# Reference orientation of the body frame w.r.t. ECI (rotates body vectors into eci), scalar-last, unit.
geometry_msgs/Quaternion orientation

# Reference body angular velocity w.r.t. ECI [rad/s], body-frame components.
geometry_msgs/Vector3 angular_velocity

# Reference angular momentum of each rotor about its spin axis [N m s].
float64[4] rotor_momentum

# Feed-forward rotor torque of the step [N m] (the reference's first-order-hold input on the step grid).
float64[4] feedforward
