# ros2 run prr_hardware hardware_bridge --ros-args --params-file <this file>
# Replaces mujoco_plant: the other nodes run with use_sim_time: false (wall time).
hardware_bridge:
  ros__parameters:
    use_sim_time: false          # no /clock: stamps are the target's samples on wall time
    address: 127.0.0.1           # local IPv4 address to bind (loopback by default)
    port: 47111                  # local UDP port
    peer_address: 127.0.0.1      # the real-time target; datagrams from anyone else are dropped
    peer_port: 47110             # the target's UDP port
    sample_time_ns: 1000000      # the target's sample time (ns); a datagram with another is rejected
    timeout: 0.02                # wall s without a valid datagram: watchdog trips, safe stop
    max_age: 0.02                # wall s: later datagrams and older commands dropped (0: off)
    safe_period: 0.01            # wall s between safe stops while the target is silent
    latch: true                  # keep the safe stop after a trip until /prr/hardware_bridge/rearm
    stamp_origin: wall           # wall: epoch = wall time of the first sample | zero: stamps from 0
    torque_limit: 100.0          # N m per active joint; commands are clipped to it
    time_scale: 1.0              # wall s per target s: 1 for a real target (> 1: a slowed-down udp_device)
    min_subscribers: 0           # joint-state subscribers to wait for before publishing the first sample
    diagnostics_period: 1.0      # wall s between /diagnostics
    expected_command_publisher: impedance_controller  # the only node commanding torques ("": any one)
