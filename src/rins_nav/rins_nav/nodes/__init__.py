"""ROS 2 nodes of rins_nav: the navigation node and its standard outputs (rclpy)."""
