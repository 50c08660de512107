# A PTR-optimized reference trajectory at its K nodes, and the solver's report.
# Between nodes the rotor torques are a first-order hold (eq. 41).

# header.stamp: when the planner published it (its node clock: simulated time under use_sim_time);
# header.frame_id: eci, the frame the node orientations are expressed in.
std_msgs/Header header

# Unique per solve (the schedule id and a suffix): states, torques and errors name the reference they follow.
string reference_id
string schedule_id

# The absolute time of node_times = 0: the schedule's start_time.
builtin_interfaces/Time start_time

# Node times from start_time [s], length K.
float64[] node_times

# States at the nodes, K x 11, row-major: [q1 q2 q3 q4 (body w.r.t. eci, scalar-last), wx wy wz [rad/s,
# body frame], r1..r4 [N m s]].
float64[] states

# Rotor torques at the nodes, K x 4, row-major [N m].
float64[] inputs

# Per node: whether it is an observation instant (LQR alpha-scaling, eq. 82). Length K.
bool[] observation

# Solver report.
bool converged
uint32 iterations
float64 solve_time              # wall time [s]
float64 j_vc                    # virtual-control cost of the last iteration
float64 j_tr                    # trust-region cost of the last iteration
float64 cost                    # objective of the last iteration
string status                   # human-readable outcome; the reason when converged is false
