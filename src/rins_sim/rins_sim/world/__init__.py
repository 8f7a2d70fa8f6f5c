"""The facts of the simulated world (numpy/numba; no rclpy)."""
