# Something the reactive planner decided (prr_reaction reactive_planner, Alg. 1 of the paper).

# header.stamp: the sample whose estimate triggered the event.
# header.frame_id: world (the frame of target).
std_msgs/Header header

# A contact was detected (wrench and ratio set).
uint8 DETECTION=0
# A reaction started (target set; chain set for a structure opening).
uint8 REACTION_START=1
# A structure opening was added to the running retraction (target and chain set).
uint8 OPENING_ADDED=2
# The structure opening of a chain would open too little: retraction instead (chain and
# opening set).
uint8 OPENING_INEFFECTIVE=3
# A contact persists: the next step of the ladder (target and step set).
uint8 ESCALATION=4
# Zero-g mode.
uint8 ZERO_G=5
# The contact is released: quiet for the dwell time, the hold outside the onset.
uint8 RELEASED=6
# The task resumed after a reaction (waypoints set).
uint8 RESUMED=7
# No classification for a reaction that needs one: retraction only.
uint8 DEGRADED=8
# Quiet, but held inside the contact onset: the hold moves to the onset (target set).
uint8 HOLD_MOVED=9
# The first retraction re-planned along the line of action of a later sample (target set).
uint8 LINE_REFINED=10
uint8 kind

# For people (what ros2 topic echo shows).
string detail

# The planned target pose (x [m], y [m], phi [rad]) in world, if has_target.
bool has_target
float64[3] target

# The estimated external wrench (f_x [N], f_y [N], m_z [N m]) in platform_aligned that
# triggered a detection, if has_wrench; ratio: its detection residual over the threshold [-].
bool has_wrench
float64[3] wrench
float64 ratio

# The chain of a structure opening, 1..3; 0 none.
uint8 chain
# OPENING_INEFFECTIVE: the elbow opening [rad] the platform rotation would give.
float64 opening
# ESCALATION: its step, 1 for the first; 0 otherwise.
uint32 step
# RESUMED: the task's waypoints left; 0 otherwise.
uint32 waypoints
