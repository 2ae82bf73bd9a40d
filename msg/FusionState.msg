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
