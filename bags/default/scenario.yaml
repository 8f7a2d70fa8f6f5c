# Scenario of the recorded run: the parameters of each stack's nodes, as they reported them
# (rins record, 2026-12-17 14:48:51)
/**:
  ros__parameters:
    duration_s: 60.0
    epoch_s: 0.0
    earth_rotation: true
    latitude_deg: 35.7
    longitude_deg: 51.4
    height_m: 0.0
    heading_deg: 0.0
    trajectory: stationary
    speed_mps: 10.0
    straight_s: 60.0
    turn_rate_dps: 3.0
    turn_deg: 90.0
    body_frame_id: base_link
    sensor_frame_id: imu_link
    roll_amplitude_deg: 5.0
    roll_period_s: 10.0
    pitch_amplitude_deg: 2.0
    pitch_period_s: 7.0
    yaw_amplitude_deg: 1.5
    yaw_period_s: 12.0
    heave_amplitude_m: 1.0
    heave_period_s: 8.0
    trajectory_file: ''
/cins/turntable:
  ros__parameters:
    scheme: none
    axis: x
    rate_dps: 36.0
    start_angle_deg: 0.0
    reverse_every_revs: 1.0
    positions: 4
    dwell_s: 10.0
    inner_axis: z
    inner_rate_dps: 0.0
    inner_start_angle_deg: 0.0
    encoder_resolution_deg: 0.0
    encoder_latency_s: 0.0
    encoder_rate_hz: 200.0
    wait_for_subscribers: 1
    wait_timeout_s: 60.0
    index_axes: 0
    max_accel_dps2: 0.0
/cins/imu:
  ros__parameters:
    rate_hz: 200.0
    output: increment
    gyro_bias_dph: [20.0, -15.0, 10.0]
    accel_bias_mps2: [0.015, -0.01, 0.02]
    gyro_scale_factor_ppm: [300.0, -200.0, 250.0]
    accel_scale_factor_ppm: [200.0, -150.0, 300.0]
    gyro_misalignment_ppm: [400.0, -300.0, 250.0, 500.0, -350.0, 200.0]
    accel_misalignment_ppm: [300.0, 200.0, -250.0, 350.0, -200.0, 150.0]
    gyro_arw_dpsh: 0.15
    accel_vrw_mpsph: 0.02
    gyro_bias_instability_dph: 2.0
    gyro_bias_corr_time_s: 100.0
    accel_bias_instability_mps2: 3.53e-05
    accel_bias_corr_time_s: 100.0
    seed: 1
    wait_for_subscribers: 2
    wait_timeout_s: 60.0
    config_timeout_s: 30.0
    gyro_bias_sigma_dph: [0.0, 0.0, 0.0]
    accel_bias_sigma_mps2: [0.0, 0.0, 0.0]
    gyro_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]
    accel_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]
    gyro_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accel_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    gyro_rrw_dphpsh: 0.0
    accel_rrw_mps2psh: 0.0
    run: -1
/cins/nav:
  ros__parameters:
    mode: cins
    output_rate_hz: 10.0
    coning_correction: true
    sculling_correction: true
    earth_model: world
    max_wait_s: 1.0
    max_encoder_gap_s: 0.1
    config_timeout_s: 30.0
    time_base: grid
    config_source: peers
    imu_rate_hz: 200.0
    imu_output: rate
    table_axes: x
    encoder_rate_hz: 100.0
    initial_state: world
    initial_latitude_deg: 0.0
    initial_longitude_deg: 0.0
    initial_height_m: 0.0
    initial_rpy_deg: [0.0, 0.0, 0.0]
    initial_velocity_ned_mps: [0.0, 0.0, 0.0]
    input_reliability: reliable
    vertical_channel: free
    height_aiding_rate_hz: 10.0
    height_aiding_noise_m: 1.0
    height_aiding_bias_m: 0.0
    height_aiding_time_constant_s: 100.0
    filter: none
    filter_states: 15
    filter_rate_hz: 1.0
    filter_propagation_hz: 10.0
    filter_noise: imu
    filter_gyro_bias_sigma_dph: 1.0
    filter_accel_bias_sigma_mps2: 0.001
    filter_gyro_scale_factor_sigma_ppm: 100.0
    filter_accel_scale_factor_sigma_ppm: 100.0
    filter_gyro_arw_dpsh: 0.01
    filter_accel_vrw_mpsph: 0.01
    filter_gyro_rrw_dphpsh: 0.0
    filter_accel_rrw_mps2psh: 0.0
    filter_attitude_sigma_deg: [0.1, 0.1, 0.5]
    filter_velocity_sigma_mps: 0.1
    filter_position_sigma_m: 1.0
    align_s: 0.0
    fine_align_s: 300.0
    zupt: none
    zupt_sigma_mps: 0.01
    fix_rate_hz: 0.0
    fix_sigma_m: 2.0
    fix_source: sim
    fix_outage_s: [0.0, 0.0]
    velocity_aiding_rate_hz: 0.0
    velocity_aiding_sigma_mps: 0.05
    odom_frame_id: odom
    fix_frame_id: ''
    health_window_s: 2.0
    health_min_rate_fraction: 0.9
    health_stale_s: 3.0
/rins/turntable:
  ros__parameters:
    scheme: continuous
    axis: x
    rate_dps: 36.0
    start_angle_deg: 0.0
    reverse_every_revs: 1.0
    positions: 4
    dwell_s: 10.0
    inner_axis: z
    inner_rate_dps: 0.0
    inner_start_angle_deg: 0.0
    encoder_resolution_deg: 0.0
    encoder_latency_s: 0.0
    encoder_rate_hz: 200.0
    wait_for_subscribers: 2
    wait_timeout_s: 60.0
    index_axes: 0
    max_accel_dps2: 0.0
/rins/imu:
  ros__parameters:
    rate_hz: 200.0
    output: increment
    gyro_bias_dph: [20.0, -15.0, 10.0]
    accel_bias_mps2: [0.015, -0.01, 0.02]
    gyro_scale_factor_ppm: [300.0, -200.0, 250.0]
    accel_scale_factor_ppm: [200.0, -150.0, 300.0]
    gyro_misalignment_ppm: [400.0, -300.0, 250.0, 500.0, -350.0, 200.0]
    accel_misalignment_ppm: [300.0, 200.0, -250.0, 350.0, -200.0, 150.0]
    gyro_arw_dpsh: 0.15
    accel_vrw_mpsph: 0.02
    gyro_bias_instability_dph: 2.0
    gyro_bias_corr_time_s: 100.0
    accel_bias_instability_mps2: 3.53e-05
    accel_bias_corr_time_s: 100.0
    seed: 1
    wait_for_subscribers: 2
    wait_timeout_s: 60.0
    config_timeout_s: 30.0
    gyro_bias_sigma_dph: [0.0, 0.0, 0.0]
    accel_bias_sigma_mps2: [0.0, 0.0, 0.0]
    gyro_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]
    accel_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]
    gyro_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accel_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    gyro_rrw_dphpsh: 0.0
    accel_rrw_mps2psh: 0.0
    run: -1
/rins/nav:
  ros__parameters:
    mode: rins
    output_rate_hz: 10.0
    coning_correction: true
    sculling_correction: true
    earth_model: world
    max_wait_s: 1.0
    max_encoder_gap_s: 0.1
    config_timeout_s: 30.0
    time_base: grid
    config_source: peers
    imu_rate_hz: 200.0
    imu_output: rate
    table_axes: x
    encoder_rate_hz: 100.0
    initial_state: world
    initial_latitude_deg: 0.0
    initial_longitude_deg: 0.0
    initial_height_m: 0.0
    initial_rpy_deg: [0.0, 0.0, 0.0]
    initial_velocity_ned_mps: [0.0, 0.0, 0.0]
    input_reliability: reliable
    vertical_channel: free
    height_aiding_rate_hz: 10.0
    height_aiding_noise_m: 1.0
    height_aiding_bias_m: 0.0
    height_aiding_time_constant_s: 100.0
    filter: none
    filter_states: 15
    filter_rate_hz: 1.0
    filter_propagation_hz: 10.0
    filter_noise: imu
    filter_gyro_bias_sigma_dph: 1.0
    filter_accel_bias_sigma_mps2: 0.001
    filter_gyro_scale_factor_sigma_ppm: 100.0
    filter_accel_scale_factor_sigma_ppm: 100.0
    filter_gyro_arw_dpsh: 0.01
    filter_accel_vrw_mpsph: 0.01
    filter_gyro_rrw_dphpsh: 0.0
    filter_accel_rrw_mps2psh: 0.0
    filter_attitude_sigma_deg: [0.1, 0.1, 0.5]
    filter_velocity_sigma_mps: 0.1
    filter_position_sigma_m: 1.0
    align_s: 0.0
    fine_align_s: 300.0
    zupt: none
    zupt_sigma_mps: 0.01
    fix_rate_hz: 0.0
    fix_sigma_m: 2.0
    fix_source: sim
    fix_outage_s: [0.0, 0.0]
    velocity_aiding_rate_hz: 0.0
    velocity_aiding_sigma_mps: 0.05
    odom_frame_id: odom
    fix_frame_id: ''
    health_window_s: 2.0
    health_min_rate_fraction: 0.9
    health_stale_s: 3.0
