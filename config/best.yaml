# The `best` profile: every extension that makes a strategy reach, each a parameter
# that is off in the paper's profile (the default), within the paper's learning
# budget of 21,000 arm steps before the tool. Apply it to the harness with
# `katana-sm reproduce katana --profile best` and to the node graph with
# `katana-sm launch paper --profile best` (or `--params config/best.yaml`).
# What each extension does alone: docs/profiles.md (static task) and
# docs/continuous-task.md (the paper's continuous task).
/dsm/dsm_controller:
  ros__parameters:
    dsm:
      select: exhaustive          # all 3^4 commands, not each joint alone
      magnitude: adaptive         # the fraction of a step that lands nearest
      respect_limits: true        # never push a joint that sits at its limit
      interpolation: local_linear # laws fitted over the nearest prototypes
      learn_interpolated: true    # ...and learned through that fit, not the winners
      recover_beyond: 0.5         # beyond this from every prototype, head back...
      recover_within: 0.4         # ...until within this (normalised L1, joint space)
    babble:                       # DSM's own exploration: see /babbling below
      mode: goal
      goal_models: ['DSM', 'COMBINED']
      goal_home: true
      goal_every: 250
      goal_noise: 0.3
      goal_tolerance_m: 0.003
/as/as_controller:
  ros__parameters:
    as:
      magnitude: adaptive
/combined/combined_controller:    # its parts as the standalone AS and DSM above
  ros__parameters:
    babble:                       # its own exploration, with its own actions, as DSM's
      mode: goal
      goal_models: ['DSM', 'COMBINED']
      goal_home: true
      goal_every: 250
      goal_noise: 0.3
      goal_tolerance_m: 0.003
    combined:
      as:
        magnitude: adaptive
      dsm:
        select: exhaustive
        magnitude: adaptive
        respect_limits: true
        interpolation: local_linear
        learn_interpolated: true
        recover_beyond: 0.5
        recover_within: 0.4
/babbling:                        # drives AS's and RL's arms, paces DSM's and COMBINED's
  ros__parameters:
    babble:
      mode: goal                  # DSM and COMBINED seek uniform goals with their own
      goal_models: ['DSM', 'COMBINED']  # actions; AS keeps the random babbling, its best
      goal_home: true             # back to the rest posture after each goal
      goal_every: 250
      goal_noise: 0.3
      goal_tolerance_m: 0.003
