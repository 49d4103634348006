# Reaching: the flange moves from the home pose to a target position on a table.
# Query: the target (x, y, z) in metres (robot base frame). Demonstrations:
# minimum-jerk Cartesian reaches, one per grid point (18 here).
format: tsm-task
version: 1
task: reach
duration: 3          # seconds
sampling_step: 0.01  # seconds between samples
tolerance: 0.01      # m: a run succeeds when the final flange error is below
grid:
  x: [0.45, 0.55, 0.65]
  y: [-0.2, 0, 0.2]
  z: [0.1, 0.25]
