"""What goes over DDS and into bags, described without rclpy.

The CDR engine (:mod:`rins_sim.wire.cdr`: byte layouts of serialized messages, columnar
codecs). Pure (numpy, rosbags); importing it applies no ROS environment, so the bag reader
and writer use it without the ROS adapters of :mod:`rins_sim.ros`.
"""
