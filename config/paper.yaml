# The paper's set-up (SPEC, "Protocol of the 4-DOF experiment") as a node graph:
# three kinematic Katanas in /as, /dsm and /rl, one babbling, one reaching task,
# one recorder. Lock-step: the arms advance one 10 ms period per command, so the
# protocol runs as fast as messages go round. Defaults of every other parameter
# are the lock-step harness's (katana_sm.experiments.katana).
/*/arm_sim:
  ros__parameters:
    mode: lockstep
    rate_hz: 100.0
    watchdog_s: 0.5
    tool_length: 0.15
/as/as_controller:
  ros__parameters:
    mode: lockstep
    controller:
      rate_hz: 100.0
/dsm/dsm_controller:
  ros__parameters:
    mode: lockstep
    controller:
      rate_hz: 100.0
/rl/rl_controller:
  ros__parameters:
    mode: lockstep
    seed: 0
    controller:
      rate_hz: 100.0
/babbling:
  ros__parameters:
    mode: lockstep
    seed: 0
    arms: ['/as', '/dsm', '/rl']
/reaching_task:
  ros__parameters:
    mode: lockstep
    seed: 0
    arms: ['/as', '/dsm', '/rl']
    exit_when_done: true
/metrics_recorder:
  ros__parameters:
    arms: ['/as', '/dsm', '/rl']
    csv_path: metrics.csv
