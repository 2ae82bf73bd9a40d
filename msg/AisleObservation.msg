# One camera frame's view of the aisle (composite_nav vision nodelet).
# Frames and signs: doc/CONVENTIONS.md. Angles in rad, lengths in m, pixels in the
# input image's coordinates (u right, v down).
std_msgs/Header header          # stamp of the source image; frame_id = base_link

bool valid                      # false: nothing usable; reason says why
string reason                   # "ok" or a short machine-readable cause, e.g. "no_left_edge"

uint8 LINE_LEFT=0
uint8 LINE_RIGHT=1
uint8 nav_line                  # which navigation line the yaw/offset refer to

uint8 YAW_LOOKAHEAD=0
uint8 YAW_LINE=1
uint8 yaw_mode                  # which yaw the vision ran with (Vision.cfg yaw_mode); the fusion follows it

float64 yaw                     # heading error selected by yaw_mode for nav_line, rad
float64 yaw_line                # paper eq. 7: heading error w.r.t. the line direction only, rad
float64 yaw_lookahead           # heading error towards the look-ahead point on the line (eq. 5 analogue), rad
float64 lateral_offset          # signed distance of base_link from the nav line, +left, m
float64 aisle_width             # measured aisle width on the floor, m
float64[2] lateral_offsets      # lateral offset from each nav line [LINE_LEFT, LINE_RIGHT], m
float64[2] yaw_lookaheads       # look-ahead yaw towards each nav line, rad

float64 reliability             # the reliability the fusion uses (default model), [0,1]
float64 reliability_paper       # eq. 8-10 with the sign fixed, [0,1]
float64 reliability_improved    # geometric consistency of the edges (README, doc/VISION.md), [0,1]
float64 width_variance          # D_V: variance of the segmented floor width over bird's-eye rows, m^2
float64 saturated_fraction      # fraction of ROI pixels at >= 250 before gamma
float64 edge_parallelism        # angle between the two edges on the floor, rad
float64 edge_residual           # RMS distance of supporting segments to the fitted edges, px
float64 gamma                   # gamma applied to the ROI (eq. 4)
uint32 n_lines                  # Hough segments that passed the filters

float32[4] left_edge            # u1 v1 u2 v2 of the left aisle edge, px
float32[4] right_edge           # u1 v1 u2 v2 of the right aisle edge, px
float32[4] left_nav             # u1 v1 u2 v2 of the left navigation line, px
float32[4] right_nav            # u1 v1 u2 v2 of the right navigation line, px
