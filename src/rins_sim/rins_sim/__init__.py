"""rins_sim: the simulated world of rins (turntable, body motion, IMU, scenarios).

Layers (each imports only the ones above it):

``world/``
    the facts of the simulated world: frames, Earth, turntable, body motion, IMU model,
    scenario table, sample grid, simulation (numpy/numba; no rclpy);
``wire/``
    what goes over DDS and into bags, without rclpy: the CDR engine;
``ros/``
    ROS adapters shared by both packages: the forced ROS environment, parameters from the
    table, message codecs, QoS and the node base;
``nodes/``
    the simulator nodes (turntable, IMU, clock).
"""

__version__ = "0.1.0"
