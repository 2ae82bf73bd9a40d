# The aisle the robot is in or heading for (composite_nav fusion nodelet, latched topic
# aisle_ahead, published when it changes). The vision nodelet pairs aisle edges for this
# width (Vision.cfg follow_route): the aisles of one route may differ in width.
std_msgs/Header header          # stamp: the control step at which it changed; frame_id: empty
int32 leg                       # index of the aisle leg in the expanded route (FusionState.leg)
float64 width                   # the aisle's width from the route, m
uint8 nav_line                  # AisleObservation.LINE_LEFT / LINE_RIGHT: the line driven in it
