# Vision in the loop (applied after paper.yaml, see katana_sm/vision_graphs.py):
# every arm is a pybullet Katana that films itself on <arm>/camera/...; a tracker
# per arm publishes that arm's hand_position from the camera. The simulator's
# ground-truth hand goes to <arm>/true_hand_position, for the recorder only: the
# errors are true distances, as in the harness, even when the camera cannot see
# the hand (its marker is hidden inside the ball it has reached).
# The ball is drawn at the reaching task's target.
# In lock-step a controller waits for a hand the camera may not see (the hand
# hides its marker): after 0.2 s without an answer the arm goes on for one period.
# Rendering costs about 20 ms a frame, so the protocol is the shortened one of
# `katana-sm reproduce katana --body pybullet --vision camera`.
/*/arm_sim:
  ros__parameters:
    backend: pybullet
    publish_hand: true
    camera_rate_hz: 100.0
    lockstep_stall_s: 0.2
/*/tracker:
  ros__parameters:
    objects: ['hand']
    image_qos: reliable
/reaching_task:
  ros__parameters:
    steps: 3000
    eval:
      every: 1000
      iterations: 500
      stops: 10
    tool:
      at_step: 2000
