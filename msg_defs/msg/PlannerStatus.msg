# Progress of the planner while it solves a schedule.

uint8 IDLE=0
uint8 SOLVING=1
uint8 CONVERGED=2
uint8 FAILED=3
uint8 REJECTED=4                # the schedule failed validation

std_msgs/Header header
string schedule_id
uint8 state
uint32 iteration
float64 j_vc
float64 j_tr
float64 elapsed                 # [s] since the solve started
uint32 queued                   # schedules waiting (latest wins: at most 1)
uint32 superseded               # schedules replaced by a newer one before their solve started
string message
