# Fusion + control state (composite_nav fusion nodelet), one per control step.
std_msgs/Header header

uint8 MODE_FUSION=0
uint8 MODE_VISION_ONLY=1
uint8 MODE_LASER_ONLY=2
uint8 mode

uint8 SOURCE_NONE=0
uint8 SOURCE_VISION=1
uint8 SOURCE_LASER=2
uint8 dominant                  # source with the larger weight

float64 yaw_vision              # rad
float64 yaw_laser               # rad
float64 reliability_vision      # [0,1] after staleness/gating
float64 reliability_laser       # [0,1]
bool vision_fresh
bool laser_fresh
float64 yaw_fused               # eq. 13, rad
float64 lateral_fused           # m
bool valid
string reason
float64 cmd_v                   # commanded linear velocity, m/s
float64 cmd_w                   # commanded angular velocity, rad/s

# Where on the route, and what the step consumed (a replay of the inputs through the core
# reproduces the step exactly; the stamp of this message is the step's time).
uint8 PHASE_IDLE=0
uint8 PHASE_FOLLOWING=1
uint8 PHASE_TURNING=2
uint8 PHASE_DWELLING=3
uint8 PHASE_STOPPING=4
uint8 PHASE_DONE=5
uint8 phase
int32 leg                       # index of the leg being driven (expanded route)
float64 along                   # m along the leg
float64 along_std               # m, the progress std (inf until the leg's first laser pose)
bool progress_gated             # this step's laser pose was not taken for the progress (progress_gate_sigmas)
float64 lateral_laser           # laser pose's signed distance from the leg's path (+ left), m; NaN if none
float64 lateral_vision          # vision's offset from the navigation line it steers by (+ left), m; NaN if none
float64 laser_excess_std        # laser's extra std from its disagreement with the vision (laser_consistency_check), m
bool on_aisle                   # the leg is an aisle (the fused line below is the aisle's navigation line)
float64 remaining               # m left on the leg's path
float64 heading_error           # robot heading relative to the path direction from the fused yaw and lateral, rad
float64 now                     # the step's time as the core saw it, s (the header stamp, unrounded)
float64 dt                      # s since the previous step
float64 yaw_rate                # odometry yaw rate used for the prediction, rad/s
float64 speed                   # odometry forward speed the noise estimator used, m/s (NaN: the navigator's own command)
time vision_stamp               # stamp of the vision observation in use (0: none)
time laser_stamp                # stamp of the localizer estimate in use (0: none)
