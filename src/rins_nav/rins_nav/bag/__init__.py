"""Bags: reading and writing rosbag2 (MCAP) bags, and what is built on them (no rclpy).

Modules: :mod:`.typestore` (message types and their complete definitions), :mod:`.writer`
(rosbag2 bags with MCAP storage, CRCs, timed flushes, the scenario stored with them),
:mod:`.reader` (bags back to arrays, fast, verified), :mod:`.fastmcap` (whole topics
through the MCAP indexes), :mod:`.integrity` (the MCAP's CRCs, chunk decoding, record
scan), :mod:`.info`, :mod:`.recover`, :mod:`.export`, :mod:`.trajectory` (the libraries of
``rins bag``'s commands, whose options are in :mod:`rins_nav.verbs.bag`) and :mod:`.renav`
(offline re-navigation). The recorder and live replay are in :mod:`rins_nav.live`.
"""
