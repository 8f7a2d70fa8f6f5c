"""The navigation core (numpy/numba; no rclpy): mechanization, the streaming navigator."""
