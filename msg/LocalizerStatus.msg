# The localizer's estimate and its own status, one per accepted scan (composite_nav
# localizer). The pose and covariance are those of amcl_pose; this message adds what amcl
# keeps to itself. How far to trust the pose along a route is the fusion's business
# (FusionState), not the localizer's.
std_msgs/Header header          # stamp of the scan; frame_id = map

bool valid                      # false: no estimate yet (no map, not initialised); reason says why
string reason
uint8 state                     # see STATE_* below
uint8 STATE_UNINITIALIZED=0
uint8 STATE_INITIALIZING=1
uint8 STATE_TRACKING=2
uint8 STATE_LOST=3

geometry_msgs/Pose2D pose       # mean pose of base_link in map (x, y m; theta rad)
float64[9] covariance           # row-major 3x3 (x, y, theta), m^2, m rad, rad^2
float64 ellipse_major           # 1-sigma semi-axis of the xy error ellipse, m
float64 ellipse_minor           # m
float64 ellipse_angle           # orientation of the major axis in map, rad
uint32 particles
float64 match_score             # fraction of used beams within match_dist of an obstacle, [0,1]
bool filter_updated             # the particle filter ran on this scan (else: no motion, pose carried)
