# Obstacle then reach on the KUKA LWR 4+: the robot's version of the paper's
# simulated experiment. The flange passes over a box of height h (m) on the table,
# then reaches sideways at speed v (m/s). 15 demonstrations on the grid below, with
# a little seeded noise that imitates kinesthetic teaching.
format: tsm-task
version: 1
task: obstacle-reach
duration: 5          # seconds (the reach starts at t = 3)
sampling_step: 0.01  # seconds between samples
noise: 0.003         # m, standard deviation of the teaching perturbation
grid:
  h: [0.05, 0.10, 0.15, 0.20, 0.25]
  v: [0.05, 0.10, 0.15]
