# The navigation node on hardware topics (a real IMU driver and a turntable encoder).
#
#   install/rins_nav/lib/rins_nav/nav_node --ros-args -r __ns:=/rins \
#       -r imu/data:=/my_imu/data -r encoder:=/my_table/encoder \
#       --params-file config/hardware_example.yaml
#
# The node needs no imu or turntable node to ask (config_source: parameters), takes the
# stamps as measured (time_base: stamps) and starts from the state given here
# (initial_state: parameters). It publishes nav/state (NED/FRD, see rins_msgs/NavState) at
# output_rate_hz and, on /diagnostics, what it received, rejected and found missing.
# docs/hardware.md says what it assumes of the topics; the same file navigates a recording
# offline: rins replay BAG --offline --params config/hardware_example.yaml --out DIR
/**:
  ros__parameters:
    sensor_frame_id: imu_link       # header.frame_id of the driver's sensor_msgs/Imu
    body_frame_id: base_link        # header.frame_id of the encoder readings
/**/nav:
  ros__parameters:
    mode: rins                      # cins for an IMU fixed to the body (no encoder)
    time_base: stamps
    config_source: parameters
    imu_rate_hz: 200.0              # nominal: gaps longer than 1.5 periods are counted
    imu_output: rate                # instantaneous samples, as sensor_msgs/Imu drivers give
    imu_axes: frd                   # the message's axes: flu for a REP 103 driver, frd, rfu,
                                    # or a signed permutation such as "y,x,-z"
    imu_mounting_rpy_deg: [0.0, 0.0, 0.0]   # the IMU's rotation in the body / table zero
    table_axes: x                   # outer to inner, sensor axes: x, z, "x,z", ...
    encoder_rate_hz: 100.0          # nominal
    encoder_source: reading         # joint_states: sensor_msgs/JointState (ros2_control)
    table_joint_names: ""           # with joint_states: the table's joints, outer to inner
    max_encoder_gap_s: 0.1          # a longer encoder drop-out stops the RINS (ERROR)
    input_reliability: best_effort  # most drivers publish with the sensor-data QoS profile
    output_rate_hz: 10.0
    earth_model: wgs84
    initial_state: parameters
    initial_latitude_deg: 35.7
    initial_longitude_deg: 51.4
    initial_height_m: 1200.0
    initial_rpy_deg: [0.0, 0.0, 90.0]         # roll, pitch, yaw of the body (FRD) in NED
    initial_velocity_ned_mps: [0.0, 0.0, 0.0]
