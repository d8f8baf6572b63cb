# The momentum observer's estimate of one joint-state sample (prr_estimation
# momentum_observer), in one message for the nodes that need all of it: the clamping
# classifier and the reactive planner. The same values but joint_velocity go out on the
# standard PoseStamped, TwistStamped, WrenchStamped and JointState estimate topics for
# tools.

# header.stamp: the joint-state sample the estimate belongs to.
# header.frame_id: world, the frame of pose and twist.
std_msgs/Header header

# The platform pose in world: position [m] (z = 0) and the rotation about z (unit
# quaternion).
geometry_msgs/Pose pose
# The platform twist in world: linear [m/s] (z = 0), angular [rad/s] (about z only).
geometry_msgs/Twist twist

# The estimated external wrench F^_ext on the platform, in platform_aligned: force along
# the world axes [N] (z = 0), moment about the platform centre [N m] (about z only).
geometry_msgs/Wrench wrench
# The detection residual F^_fast, in the same frame: faster and noisier than wrench.
geometry_msgs/Wrench detection_wrench
# The detection residual at the active joints A1, A2, A3, tau^_fast [N m].
float64[3] detection_joint_torque
# The joint rates of the estimated twist [rad/s], in the joint state's order (active joints
# A1..A3, then the elbows): the detection thresholds grow near a joint at rest.
float64[6] joint_velocity
