# ros2 run prr_reaction reactive_planner --ros-args --params-file <this file>
# The scenario's `reaction:` block overrides the reaction parameters below.
reactive_planner:
  ros__parameters:
    use_sim_time: true
    scenario: free_motion              # start pose, task and reaction come from the scenario
    strategy: ""                       # "" = the scenario's; none | zero_g | retraction |
                                       # structure_opening | retraction_opening | retraction_measured
    stiffness: [2000.0, 2000.0, 85.0]  # nominal K_d (N/m, N/m, N m/rad), the paper's
    damping_ratio: [1.0, 1.0, 1.0]     # D_xi
    sample_time_ns: 1000000
    eps_r: [10.0, 10.0, 1.0]           # reaction thresholds (N, N, N m), the paper's
    eps_g: [40.0, 40.0, 4.0]           # zero-g thresholds = 4 eps_r
    d_react: 0.05                      # retraction distance (m)
    gamma_deg: 5.0                     # structure opening angle |gamma|
    reaction_stiffness: [2000.0, 2000.0, 85.0]   # K~ during and after a reaction
    release: [3.0, 3.0, 0.3]           # force below this for `dwell` s ends the hold
    dwell: 0.3                         # s
    classifier_timeout: 0.2            # wall s to wait for a needed classification
    input_timeout: 0.5         # wall s without estimates before saying the observer is lost
