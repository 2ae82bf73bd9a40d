# Laser half of the method (composite_nav localizer): pose-derived yaw and reliability.
std_msgs/Header header          # stamp of the scan; frame_id = map

bool valid
string reason
uint8 state                     # localizer state, see STATE_* below
uint8 STATE_UNINITIALIZED=0
uint8 STATE_INITIALIZING=1
uint8 STATE_TRACKING=2
uint8 STATE_LOST=3

geometry_msgs/Pose2D pose       # mean pose in map (x, y m; theta rad)
float64[9] covariance           # row-major 3x3 (x, y, theta)
float64 ellipse_major           # 1-sigma semi-axis of the xy error ellipse, m
float64 ellipse_minor           # m
float64 ellipse_angle           # orientation of the major axis in map, rad
uint32 particles
float64 match_score             # fraction of beams that agree with the map, [0,1]

float64 yaw                     # eq. 5 heading error towards the look-ahead point, rad
float64 cross_track             # signed distance from the inspection line, +left, m
float64 reliability             # eq. 11-12 with the sign fixed, [0,1]
