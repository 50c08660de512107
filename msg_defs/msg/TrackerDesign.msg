# One gain design the tracker flies: what it was designed with, for which reference (latched, so that a
# recording holds every design flown and an analysis can re-design exactly what the tracker used). Sent
# once, with the design's first command.

std_msgs/Header header              # stamp: the stamp of the first state it answered (from then on it commands)
string reference_id                 # the reference it tracks
uint64 design                       # the design's sequence number in this tracker
string reason                       # why it was made: "new reference", "alpha changed", "wheel fault", ...
string controller                   # the control law (tvlqr, eigenaxis, ...)
float64 dt                          # [s] control step
float64 alpha                       # weight scale at observation nodes (eq. 82)
float64[] q_weights                 # diagonal of Q (empty: the default weights)
float64[] r_weights                 # diagonal of R (empty: the default weights)
string[] failed_wheels              # wheels the design does not command
float64 design_time                 # [s] wall time the design took
