# The impedance controller's set-point for one sample (prr_reaction reactive_planner ->
# prr_control impedance_controller): the desired planar platform state and the impedance.
# SI units; planar quantities are (x, y, phi) with phi the yaw about z.

# header.stamp: the sample this set-point is for.
# header.frame_id: world; pose, twist and acceleration are in it.
std_msgs/Header header

# Desired platform pose (x [m], y [m], phi [rad]).
float64[3] pose
# Desired platform twist (v_x [m/s], v_y [m/s], omega_z [rad/s]).
float64[3] twist
# Desired platform acceleration (a_x [m/s^2], a_y [m/s^2], alpha_z [rad/s^2]).
float64[3] acceleration

# Controller mode (the controller's modes, prr_msgs_py.names.CONTROLLER_MODES).
uint8 MODE_NORMAL=0
uint8 MODE_REDUCED=1
uint8 MODE_ZERO_G=2
uint8 mode

# Cartesian stiffness (k_x [N/m], k_y [N/m], k_r [N m/rad]); the controller decides which
# values it accepts.
float64[3] stiffness
# Damping ratios (D_xi_x, D_xi_y, D_xi_r) [-] of the Cartesian impedance.
float64[3] damping_ratio
