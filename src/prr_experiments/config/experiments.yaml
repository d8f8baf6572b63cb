# The paper's section V experiments as sweeps over shipped base scenarios (SPEC section 6).
# Every run's scenario is derived from its base: same contact partner and direction of
# motion, the start moved so that contact comes `lead_time` s after full task speed.
# `paper` holds the paper's reported numbers for the results table.
# Clampings run on all three chains at poses where structure opening acts
# (|dq_p,i/dx_r| >= 0.1, scenarios clamp_chainN_open); the home-pose clamp, where the
# base joint, platform centre and coupling joint of chain 1 are in line and the opening
# turns the elbow by 0.05 deg, is kept as the named hard case clamp_home.
lead_time: 0.2
experiments:
  strategy_collision:
    speed: 0.25
    reaction_stiffness: 2.0          # K~ (N/mm)
    cases:
      platform: {base: platform_collision}
    sweep: {key: strategy, values: [none, zero_g, retraction, retraction_measured]}
    paper: {platform: "ZG ends contact 34 ms, RM 74 ms after reaction start"}
  strategy_clamping:
    speed: 0.05
    reaction_stiffness: 2.0
    cases:
      clamp_chain1: {base: clamp_chain1_open}
      clamp_chain2: {base: clamp_chain2_open}
      clamp_chain3: {base: clamp_chain3_open}
      clamp_home: {base: clamp_chain1}       # hard case: dq_p1/dx_r ~ 0, opening acts not
    sweep: {key: strategy, values: [zero_g, retraction, structure_opening, retraction_opening]}
    paper: {all: "ZG does not release (cogging); RM fastest; all others < 110 ms"}
  stiffness:
    speed: 0.4
    cases:
      platform: {base: platform_collision, strategy: retraction}
      link1: {base: link1_collision, strategy: retraction}
      link2: {base: link2_collision, strategy: retraction}
      clamp_chain1: {base: clamp_chain1_open, strategy: structure_opening}
      clamp_chain2: {base: clamp_chain2_open, strategy: structure_opening}
      clamp_chain3: {base: clamp_chain3_open, strategy: structure_opening}
      clamp_home: {base: clamp_chain1, strategy: structure_opening}
    sweep: {key: k, values: [0.1, 0.5, 1.0, 2.0]}
    paper: {all: "peak <= 70 N (platform); contact gone 55 ms (softest) to 100 ms (stiffest)"}
  velocity:
    reaction_stiffness: 2.0
    cases:
      platform: {base: platform_collision, strategy: retraction}
      link1: {base: link1_collision, strategy: retraction}
      link2: {base: link2_collision, strategy: retraction}
      clamp_chain1: {base: clamp_chain1_open, strategy: structure_opening}
      clamp_chain2: {base: clamp_chain2_open, strategy: structure_opening}
      clamp_chain3: {base: clamp_chain3_open, strategy: structure_opening}
      clamp_home: {base: clamp_chain1, strategy: structure_opening}
    sweep: {key: speed, values: [0.05, 0.13, 0.25, 0.37, 0.42]}
    paper: {all: "detected < 40 ms, ended < 90 ms (platform); peaks 60 N link 2 and clamp, 30 N link 1; all < 130 ms"}
