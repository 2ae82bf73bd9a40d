"""Offline tools for composite_nav (paper Sec. III-A and IV-A).

Calibration (camera intrinsics, floor homography), ArUco ground truth, vision
parameter tuning and trajectory evaluation.  Nothing here needs a ROS install:
bags are read and written through ``rosbags``.  Each tool is a module with a
``main(argv) -> int`` entry point and argparse parsing kept apart from the logic.
"""
