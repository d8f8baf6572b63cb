# One contact as the force-torque sensor saw it (prr_sim fts_evaluator), with the planner's
# events; published when the contact ends, or at shutdown for one still open.
# Times [s] are the sensor's sample times (simulated time in simulation); NaN where it did
# not happen.

# header.stamp: the contact's start. header.frame_id: fts (the force-torque sensor).
std_msgs/Header header

# The contact's number in the run, from 0.
uint32 index
# First sample with |f_C| above the evaluator's force threshold [s].
float64 start
# The planner's detection event in the contact [s]; NaN if not detected.
float64 detection
# The first sample commanded with the reaction (the event's sample + 1) [s]; NaN if none.
float64 reaction_start
# |f_C| back to 0 [s]; NaN while the contact is open.
float64 end
# Peak contact force |f_C| [N] and its time [s].
float64 peak_force
float64 peak_time
# ISO/TS 15066 body region of the contact partner (e.g. lower_arm), and its transient limit
# of the contact force [N].
string body_region
float64 iso_transient_limit
# peak_force < iso_transient_limit.
bool below_iso
# The contact ended (|f_C| back to 0); false for one still open at shutdown.
bool released
