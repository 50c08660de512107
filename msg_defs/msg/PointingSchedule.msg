# A pointing schedule: the input of the Minimum-Effort Multi-Target Pointing problem (17)-(28).

uint8 FORM_PENALTY=0        # attitude and rate errors penalized in the objective (17)
uint8 FORM_CONSTRAINT=1     # attitude and rate errors bounded by eps_q, eps_w (25)-(26)

# header.stamp: when the schedule was made (constant across republishes); frame_id: eci, the frame of the
# target orientations (body w.r.t. eci, scalar-last as the paper's eq. 5).
std_msgs/Header header
string schedule_id

# The absolute time of time_from_start = 0 (on the suite's time base: simulated time under use_sim_time).
builtin_interfaces/Time start_time

# Fixed final time t_f [s] and the number of temporal nodes K (eq. 38), equally spaced on [0, t_f].
float64 horizon
uint32 node_count

# State at t = 0 (eq. 23); its step field is ignored.
GyrostatState initial_state

# Desired attitudes, sorted by time_from_start, each within [0, horizon].
AttitudeTarget[] targets

# Weights of (17): gamma on the rate error, rho on the control effort.
float64 gamma
float64 rho

uint8 form
float64 eps_q                   # (25), used when form == FORM_CONSTRAINT
float64 eps_w                   # (26) [rad/s], used when form == FORM_CONSTRAINT

# Terminal condition (24): a final orientation, when has_final_orientation; w(t_f) = 0 when final_rate_zero.
bool has_final_orientation
geometry_msgs/Quaternion final_orientation
bool final_rate_zero

# Optional bounds: instantaneous power (27) [W] and total energy (28) [J]; 0 means no bound.
float64 max_power
float64 max_energy
