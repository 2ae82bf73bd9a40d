#!/usr/bin/python3
"""Relays topics unchanged, except inside a cut window: a stand-in for sensors failing.

Params: ~topics [[in, out], ...]; ~cut [t0, t1] sim seconds after ~clock_origin (absolute
ROS time, s; default: the time of the first relayed message); nothing is forwarded while
t0 <= t < t1. Message types are taken from the publisher's
connection header, so any type is relayed. Python 3.8-compatible.
"""
import rospy
import roslib.message


def main():
    rospy.init_node("cut_relay")
    topics = rospy.get_param("~topics")
    cut = rospy.get_param("~cut", [1e9, 1e9])
    state = {"t0": rospy.get_param("~clock_origin", None), "dropped": 0, "cut_logged": False, "resume_logged": False}
    pubs = {}

    def make_cb(src, dst):
        def cb(msg):
            now = rospy.get_rostime().to_sec()
            if state["t0"] is None:
                state["t0"] = now
            s = now - state["t0"]
            if cut[0] <= s < cut[1]:
                state["dropped"] += 1
                if not state["cut_logged"]:
                    state["cut_logged"] = True
                    rospy.logwarn("cut_relay: cutting %s at %.2f s", [t[0] for t in topics], s)
                return
            if s >= cut[1] and state["cut_logged"] and not state["resume_logged"]:
                state["resume_logged"] = True
                rospy.logwarn("cut_relay: resuming at %.2f s (%d messages dropped)", s, state["dropped"])
            pub = pubs.get(dst)
            if pub is None:
                cls = roslib.message.get_message_class(msg._connection_header["type"])
                pub = pubs[dst] = rospy.Publisher(dst, cls, queue_size=10)
                rospy.sleep(0.0)
            raw = msg._buff
            m = pub.data_class()
            m.deserialize(raw)
            pub.publish(m)
        return cb

    for src, dst in topics:
        rospy.Subscriber(src, rospy.AnyMsg, make_cb(src, dst), queue_size=10)
    rospy.spin()


if __name__ == "__main__":
    main()
