# Case 25 of `python bench/unseen_contacts.py --seed 60606` with the paper's per-axis
# detection: a 0.3 m/s hit of chain 3's link 1 against a 62 N/mm partner.
name: per_axis_chain3_link1
start_pose:
- -0.06820762908698713
- -0.1845186787727697
- 10.402747646703586
task:
  speed: 0.3
  waypoints:
  - - -0.22929093901108114
    - -0.15116575890211545
    - 10.402747646703586
  angular_speed_deg: 59.99999999999999
  acceleration: 2.0
  jerk: 100.0
contact:
  type: obstacle
  center:
  - 0.18384018194791152
  - -0.6234542806583682
  radius: 0.05668057229878559
  stiffness: 62016.28415508288
  damping: 20.0
  bodies:
  - chain3_link1
  body_region: lower_arm
realism:
  quantization: true
  torque_noise: 0.02
  friction_scale: 1.2
  cogging: 0.15
  cogging_periods: 32
  inertia_scale: 1.03
  seed: 99025
reaction:
  strategy: retraction
  reaction_stiffness:
  - 2000.0
  - 2000.0
  - 85.0
  detection:
    mode: per_axis
duration: 1.1
