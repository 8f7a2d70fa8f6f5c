"""The rclpy parts of bags and runs: the recorder, live replay, the ``rins run`` supervisor."""
