# The navigation filter's view of its own errors (nav.filter: ekf), published beside each
# nav/state. All values are SI. The error states, in this order (docs/filter.md):
#   0-2   attitude error about N, E, D [rad] (C_nb,est = exp([psi x]) C_nb,true)
#   3-5   velocity error N, E, D [m/s]
#   6-8   position error N, E, D [m]
#   9-11  gyro bias left in the compensated samples, sensor x, y, z [rad/s]
#   12-14 accelerometer bias left, sensor x, y, z [m/s^2]
#   15-17 gyro scale-factor error left, sensor x, y, z [1] (21 states)
#   18-20 accelerometer scale-factor error left, sensor x, y, z [1] (21 states)

# stamp = the nav/state it belongs to; frame_id = "ned".
std_msgs/Header header

# NavState.MODE_CINS or NavState.MODE_RINS.
uint8 mode

# Number of error states (15 or 21).
uint8 n_states

# Standard deviation of each error state, length n_states.
float64[] sigma

# The sensor errors the filter has estimated and removes from every sample (b_g, b_a and,
# with 21 states, k_g, k_a), length n_states - 9.
float64[] sensor_errors

# Covariance of the navigation error states 0-8, row-major 9 x 9.
float64[81] navigation_covariance
