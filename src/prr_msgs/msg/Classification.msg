# The clamping classifier's verdict on one sample (prr_reaction clamping_classifier).
# Computed from the momentum observer's estimate of that sample: the external wrench
# F^_ext = (f_x, f_y, m_z) (frame platform_aligned) and the estimated platform pose.

# header.stamp: the sample classified (the stamp of the estimate used).
# header.frame_id: world, the plane in which the distances below are measured.
std_msgs/Header header

uint8 COLLISION=0
uint8 CLAMPING=1
# COLLISION or CLAMPING: CLAMPING when p_clamping >= 0.5.
uint8 contact

uint8 CHAIN_NONE=0
# The clamped chain, 1..3 (the most probable chain of FNN 2); CHAIN_NONE for a collision.
uint8 chain

# P(clamping) of FNN 1, in [0, 1].
float64 p_clamping
# P(clamping at chain i) of FNN 2, i = 1..3, in [0, 1], summing to 1. FNN 2 runs on every
# sample, so these are set for a collision too.
float64[3] p_chain

# Distances [m] of the estimated line of action of F^_ext (eq. 16 of the paper) to the
# coupling joint C_i (d_i), the base joint A_i and the elbow joint B_i of chain i = 1..3.
# All 0 when |(f_x, f_y)| is below the classifier's minimum force (no line of action).
float64[3] d
float64[3] d_base
float64[3] d_elbow
