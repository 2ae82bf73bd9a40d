#!/usr/bin/python3
"""Sends move_base one goal and reports how it ended (test helper for the navigation-stack tier).

Params (private): goal [x, y, yaw] in map; frame (map); delay (sim s after the first clock
message, 5); result_param (where to write the final state text, ~result).
"""
import math

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal


def main():
    rospy.init_node("send_goal")
    x, y, yaw = rospy.get_param("~goal")
    delay = rospy.get_param("~delay", 5.0)
    while not rospy.is_shutdown() and rospy.get_rostime().to_sec() == 0.0:
        rospy.sleep(0.05)
    t0 = rospy.get_rostime().to_sec()
    while not rospy.is_shutdown() and rospy.get_rostime().to_sec() - t0 < delay:
        rospy.sleep(0.1)
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not client.wait_for_server(rospy.Duration(60.0)):
        rospy.logerr("send_goal: no move_base action server")
        rospy.set_param("~result", "no server")
        return
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = rospy.get_param("~frame", "map")
    g.target_pose.header.stamp = rospy.Time.now()
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    rospy.loginfo("send_goal: (%.2f, %.2f, %.2f)", x, y, yaw)
    rospy.set_param("~result", "active")
    client.send_goal(g)
    client.wait_for_result()
    state = client.get_state()
    names = {getattr(GoalStatus, n): n for n in dir(GoalStatus) if n.isupper() and isinstance(getattr(GoalStatus, n), int)}
    rospy.loginfo("send_goal: finished %s at sim %.1f s", names.get(state, state), rospy.get_rostime().to_sec())
    rospy.set_param("~result", names.get(state, str(state)))
    rospy.spin()


if __name__ == "__main__":
    main()
