"""ROS 2 nodes of rins_sim: the turntable, IMU and clock nodes (rclpy)."""
