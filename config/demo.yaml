# A shortened protocol for `make demo` (applied after paper.yaml): 3000 babbling
# steps, an evaluation every 1000 on a 1000-iteration task with 24 stops, the
# tool after 2000 steps.
/reaching_task:
  ros__parameters:
    steps: 3000
    eval:
      every: 1000
      iterations: 1000
      stops: 24
    tool:
      at_step: 2000
