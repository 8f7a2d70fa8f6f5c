"""rins_nav: navigation (CINS and RINS mechanization) and analysis of rins runs.

Layers, lowest first (each imports only the ones before it; docs/architecture.md):

``interrupt``
    a stop signal as a clean stop of a command;
``core/``
    the navigation: mechanization kernels, the streaming navigator every path feeds, errors,
    closed forms, the paper's open-loop view, offline runs (no rclpy);
``bag/``
    rosbag2/MCAP reading and writing, offline re-navigation of a bag (no rclpy);
``report/`` and ``campaign/``
    figures and tables of runs, Monte Carlo campaigns on Dask (no rclpy);
``nodes/``
    the navigation node (subscribe, decode, push to the core, publish);
``live/``
    the rclpy parts of bags (recorder, live replay) and the ``rins run`` supervisor;
``verbs/`` and ``cli``
    the ``rins`` command: one module per verb turning options into calls of the above.
"""

__version__ = "0.1.0"
