rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    rins.scenario: "# Scenario of the recorded run: the parameters of each stack's
      nodes, as they reported them\n# (rins record, 2026-12-17 14:48:51)\n/**:\n \
      \ ros__parameters:\n    duration_s: 60.0\n    epoch_s: 0.0\n    earth_rotation:
      true\n    latitude_deg: 35.7\n    longitude_deg: 51.4\n    height_m: 0.0\n \
      \   heading_deg: 0.0\n    trajectory: stationary\n    speed_mps: 10.0\n    straight_s:
      60.0\n    turn_rate_dps: 3.0\n    turn_deg: 90.0\n    body_frame_id: base_link\n\
      \    sensor_frame_id: imu_link\n    roll_amplitude_deg: 5.0\n    roll_period_s:
      10.0\n    pitch_amplitude_deg: 2.0\n    pitch_period_s: 7.0\n    yaw_amplitude_deg:
      1.5\n    yaw_period_s: 12.0\n    heave_amplitude_m: 1.0\n    heave_period_s:
      8.0\n    trajectory_file: ''\n/cins/turntable:\n  ros__parameters:\n    scheme:
      none\n    axis: x\n    rate_dps: 36.0\n    start_angle_deg: 0.0\n    reverse_every_revs:
      1.0\n    positions: 4\n    dwell_s: 10.0\n    inner_axis: z\n    inner_rate_dps:
      0.0\n    inner_start_angle_deg: 0.0\n    encoder_resolution_deg: 0.0\n    encoder_latency_s:
      0.0\n    encoder_rate_hz: 200.0\n    wait_for_subscribers: 1\n    wait_timeout_s:
      60.0\n    index_axes: 0\n    max_accel_dps2: 0.0\n/cins/imu:\n  ros__parameters:\n\
      \    rate_hz: 200.0\n    output: increment\n    gyro_bias_dph: [20.0, -15.0,
      10.0]\n    accel_bias_mps2: [0.015, -0.01, 0.02]\n    gyro_scale_factor_ppm:
      [300.0, -200.0, 250.0]\n    accel_scale_factor_ppm: [200.0, -150.0, 300.0]\n\
      \    gyro_misalignment_ppm: [400.0, -300.0, 250.0, 500.0, -350.0, 200.0]\n \
      \   accel_misalignment_ppm: [300.0, 200.0, -250.0, 350.0, -200.0, 150.0]\n \
      \   gyro_arw_dpsh: 0.15\n    accel_vrw_mpsph: 0.02\n    gyro_bias_instability_dph:
      2.0\n    gyro_bias_corr_time_s: 100.0\n    accel_bias_instability_mps2: 3.53e-05\n\
      \    accel_bias_corr_time_s: 100.0\n    seed: 1\n    wait_for_subscribers: 2\n\
      \    wait_timeout_s: 60.0\n    config_timeout_s: 30.0\n    gyro_bias_sigma_dph:
      [0.0, 0.0, 0.0]\n    accel_bias_sigma_mps2: [0.0, 0.0, 0.0]\n    gyro_scale_factor_sigma_ppm:
      [0.0, 0.0, 0.0]\n    accel_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]\n    gyro_misalignment_sigma_ppm:
      [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n    accel_misalignment_sigma_ppm: [0.0, 0.0,
      0.0, 0.0, 0.0, 0.0]\n    gyro_rrw_dphpsh: 0.0\n    accel_rrw_mps2psh: 0.0\n\
      \    run: -1\n/cins/nav:\n  ros__parameters:\n    mode: cins\n    output_rate_hz:
      10.0\n    coning_correction: true\n    sculling_correction: true\n    earth_model:
      world\n    max_wait_s: 1.0\n    max_encoder_gap_s: 0.1\n    config_timeout_s:
      30.0\n    time_base: grid\n    config_source: peers\n    imu_rate_hz: 200.0\n\
      \    imu_output: rate\n    table_axes: x\n    encoder_rate_hz: 100.0\n    initial_state:
      world\n    initial_latitude_deg: 0.0\n    initial_longitude_deg: 0.0\n    initial_height_m:
      0.0\n    initial_rpy_deg: [0.0, 0.0, 0.0]\n    initial_velocity_ned_mps: [0.0,
      0.0, 0.0]\n    input_reliability: reliable\n    vertical_channel: free\n   \
      \ height_aiding_rate_hz: 10.0\n    height_aiding_noise_m: 1.0\n    height_aiding_bias_m:
      0.0\n    height_aiding_time_constant_s: 100.0\n    filter: none\n    filter_states:
      15\n    filter_rate_hz: 1.0\n    filter_propagation_hz: 10.0\n    filter_noise:
      imu\n    filter_gyro_bias_sigma_dph: 1.0\n    filter_accel_bias_sigma_mps2:
      0.001\n    filter_gyro_scale_factor_sigma_ppm: 100.0\n    filter_accel_scale_factor_sigma_ppm:
      100.0\n    filter_gyro_arw_dpsh: 0.01\n    filter_accel_vrw_mpsph: 0.01\n  \
      \  filter_gyro_rrw_dphpsh: 0.0\n    filter_accel_rrw_mps2psh: 0.0\n    filter_attitude_sigma_deg:
      [0.1, 0.1, 0.5]\n    filter_velocity_sigma_mps: 0.1\n    filter_position_sigma_m:
      1.0\n    align_s: 0.0\n    fine_align_s: 300.0\n    zupt: none\n    zupt_sigma_mps:
      0.01\n    fix_rate_hz: 0.0\n    fix_sigma_m: 2.0\n    fix_source: sim\n    fix_outage_s:
      [0.0, 0.0]\n    velocity_aiding_rate_hz: 0.0\n    velocity_aiding_sigma_mps:
      0.05\n    odom_frame_id: odom\n    fix_frame_id: ''\n    health_window_s: 2.0\n\
      \    health_min_rate_fraction: 0.9\n    health_stale_s: 3.0\n/rins/turntable:\n\
      \  ros__parameters:\n    scheme: continuous\n    axis: x\n    rate_dps: 36.0\n\
      \    start_angle_deg: 0.0\n    reverse_every_revs: 1.0\n    positions: 4\n \
      \   dwell_s: 10.0\n    inner_axis: z\n    inner_rate_dps: 0.0\n    inner_start_angle_deg:
      0.0\n    encoder_resolution_deg: 0.0\n    encoder_latency_s: 0.0\n    encoder_rate_hz:
      200.0\n    wait_for_subscribers: 2\n    wait_timeout_s: 60.0\n    index_axes:
      0\n    max_accel_dps2: 0.0\n/rins/imu:\n  ros__parameters:\n    rate_hz: 200.0\n\
      \    output: increment\n    gyro_bias_dph: [20.0, -15.0, 10.0]\n    accel_bias_mps2:
      [0.015, -0.01, 0.02]\n    gyro_scale_factor_ppm: [300.0, -200.0, 250.0]\n  \
      \  accel_scale_factor_ppm: [200.0, -150.0, 300.0]\n    gyro_misalignment_ppm:
      [400.0, -300.0, 250.0, 500.0, -350.0, 200.0]\n    accel_misalignment_ppm: [300.0,
      200.0, -250.0, 350.0, -200.0, 150.0]\n    gyro_arw_dpsh: 0.15\n    accel_vrw_mpsph:
      0.02\n    gyro_bias_instability_dph: 2.0\n    gyro_bias_corr_time_s: 100.0\n\
      \    accel_bias_instability_mps2: 3.53e-05\n    accel_bias_corr_time_s: 100.0\n\
      \    seed: 1\n    wait_for_subscribers: 2\n    wait_timeout_s: 60.0\n    config_timeout_s:
      30.0\n    gyro_bias_sigma_dph: [0.0, 0.0, 0.0]\n    accel_bias_sigma_mps2: [0.0,
      0.0, 0.0]\n    gyro_scale_factor_sigma_ppm: [0.0, 0.0, 0.0]\n    accel_scale_factor_sigma_ppm:
      [0.0, 0.0, 0.0]\n    gyro_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0,
      0.0]\n    accel_misalignment_sigma_ppm: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n   \
      \ gyro_rrw_dphpsh: 0.0\n    accel_rrw_mps2psh: 0.0\n    run: -1\n/rins/nav:\n\
      \  ros__parameters:\n    mode: rins\n    output_rate_hz: 10.0\n    coning_correction:
      true\n    sculling_correction: true\n    earth_model: world\n    max_wait_s:
      1.0\n    max_encoder_gap_s: 0.1\n    config_timeout_s: 30.0\n    time_base:
      grid\n    config_source: peers\n    imu_rate_hz: 200.0\n    imu_output: rate\n\
      \    table_axes: x\n    encoder_rate_hz: 100.0\n    initial_state: world\n \
      \   initial_latitude_deg: 0.0\n    initial_longitude_deg: 0.0\n    initial_height_m:
      0.0\n    initial_rpy_deg: [0.0, 0.0, 0.0]\n    initial_velocity_ned_mps: [0.0,
      0.0, 0.0]\n    input_reliability: reliable\n    vertical_channel: free\n   \
      \ height_aiding_rate_hz: 10.0\n    height_aiding_noise_m: 1.0\n    height_aiding_bias_m:
      0.0\n    height_aiding_time_constant_s: 100.0\n    filter: none\n    filter_states:
      15\n    filter_rate_hz: 1.0\n    filter_propagation_hz: 10.0\n    filter_noise:
      imu\n    filter_gyro_bias_sigma_dph: 1.0\n    filter_accel_bias_sigma_mps2:
      0.001\n    filter_gyro_scale_factor_sigma_ppm: 100.0\n    filter_accel_scale_factor_sigma_ppm:
      100.0\n    filter_gyro_arw_dpsh: 0.01\n    filter_accel_vrw_mpsph: 0.01\n  \
      \  filter_gyro_rrw_dphpsh: 0.0\n    filter_accel_rrw_mps2psh: 0.0\n    filter_attitude_sigma_deg:
      [0.1, 0.1, 0.5]\n    filter_velocity_sigma_mps: 0.1\n    filter_position_sigma_m:
      1.0\n    align_s: 0.0\n    fine_align_s: 300.0\n    zupt: none\n    zupt_sigma_mps:
      0.01\n    fix_rate_hz: 0.0\n    fix_sigma_m: 2.0\n    fix_source: sim\n    fix_outage_s:
      [0.0, 0.0]\n    velocity_aiding_rate_hz: 0.0\n    velocity_aiding_sigma_mps:
      0.05\n    odom_frame_id: odom\n    fix_frame_id: ''\n    health_window_s: 2.0\n\
      \    health_min_rate_fraction: 0.9\n    health_stale_s: 3.0\n"
  duration:
    nanoseconds: 189449631910
  files:
  - duration:
      nanoseconds: 189449631910
    message_count: 103971
    path: default.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 103971
  relative_file_paths:
  - default.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 119
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1\n- avoid_ros_namespace_conventions:
        false\n  deadline: {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability:
        2\n  history: 3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness:
        1\n  liveliness_lease_duration: {nsec: 854775807, sec: 9223372036}\n  reliability:
        1"
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  - message_count: 601
    topic_metadata:
      name: /cins/nav/state
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavState
      type_description_hash: 
        RIHS01_c9cdf5444c71290246e0e282f9ecc8ce56724b47dcf60264cedb9dcb4d7d357f
  - message_count: 601
    topic_metadata:
      name: /cins/nav/odometry
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 601
    topic_metadata:
      name: /cins/nav/fix
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/NavSatFix
      type_description_hash: 
        RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404
  - message_count: 601
    topic_metadata:
      name: /cins/nav/error
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavError
      type_description_hash: 
        RIHS01_0e4ff86f19a44bfef70ede6ca858524f8b6e2230489fead950989cafa8b2a89b
  - message_count: 12001
    topic_metadata:
      name: /cins/truth
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavState
      type_description_hash: 
        RIHS01_c9cdf5444c71290246e0e282f9ecc8ce56724b47dcf60264cedb9dcb4d7d357f
  - message_count: 12001
    topic_metadata:
      name: /rins/truth
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavState
      type_description_hash: 
        RIHS01_c9cdf5444c71290246e0e282f9ecc8ce56724b47dcf60264cedb9dcb4d7d357f
  - message_count: 601
    topic_metadata:
      name: /rins/nav/state
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavState
      type_description_hash: 
        RIHS01_c9cdf5444c71290246e0e282f9ecc8ce56724b47dcf60264cedb9dcb4d7d357f
  - message_count: 601
    topic_metadata:
      name: /rins/nav/error
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/NavError
      type_description_hash: 
        RIHS01_0e4ff86f19a44bfef70ede6ca858524f8b6e2230489fead950989cafa8b2a89b
  - message_count: 601
    topic_metadata:
      name: /rins/nav/odometry
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 601
    topic_metadata:
      name: /rins/nav/fix
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/NavSatFix
      type_description_hash: 
        RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404
  - message_count: 3038
    topic_metadata:
      name: /clock
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 12001
    topic_metadata:
      name: /rins/encoder
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/EncoderReading
      type_description_hash: 
        RIHS01_cb25926deacb7e8422672758264855155611a87a0f3597095e120bfb4ac4d8a2
  - message_count: 12001
    topic_metadata:
      name: /rins/joint_states
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 12001
    topic_metadata:
      name: /cins/encoder
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: rins_msgs/msg/EncoderReading
      type_description_hash: 
        RIHS01_cb25926deacb7e8422672758264855155611a87a0f3597095e120bfb4ac4d8a2
  - message_count: 12001
    topic_metadata:
      name: /cins/joint_states
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 12000
    topic_metadata:
      name: /cins/imu/data
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 12000
    topic_metadata:
      name: /rins/imu/data
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  version: 8
