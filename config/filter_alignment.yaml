# Alignment and self-calibration with the navigation filter on a stationary base: coarse
# alignment (levelling and gyrocompassing) for 120 s while the table turns about x at
# 36 deg/s, then zero-velocity updates for 300 s, with GNSS-like position fixes at 1 Hz
# (2 m per axis) for the whole run; 15 error states, the sensor model taken from the imu
# section. Put an IMU preset after it, e.g.
#   rins sim --params config/filter_alignment.yaml config/presets/adis16465_1.yaml --out DIR
# which writes filter.csv (estimates and sigmas) beside errors.csv. docs/filter.md.
/**:
  ros__parameters:
    duration_s: 900.0
    latitude_deg: 35.7
    longitude_deg: 51.4
    height_m: 0.0
    heading_deg: 30.0
    trajectory: stationary
/**/turntable:
  ros__parameters:
    scheme: continuous
    axis: x
    rate_dps: 36.0
/**/nav:
  ros__parameters:
    mode: rins
    output_rate_hz: 1.0
    filter: ekf
    filter_states: 15
    filter_rate_hz: 1.0
    filter_propagation_hz: 10.0
    filter_noise: imu
    align_s: 120.0
    zupt: align
    fine_align_s: 300.0
    zupt_sigma_mps: 0.01
    fix_rate_hz: 1.0
    fix_sigma_m: 2.0
    fix_source: sim
