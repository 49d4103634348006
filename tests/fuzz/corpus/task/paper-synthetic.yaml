# The simulated experiment of Hangl, Ugur and Piater (section IV): an obstacle of
# height h is passed (t <= 3), then a reaching movement at speed v follows.
#   y(t) = h exp(-(t - 1)^2 / 1.2)                   t <= 3
#   y(t) = h exp(-(t - 1)^2 / 1.2) + 0.1 h v (t - 3)   t > 3
# simulate-lwr demos writes one demonstration per grid point (15 here).
format: tsm-task
version: 1
task: paper-synthetic
duration: 5          # seconds: t in [0, duration]
sampling_step: 0.01  # seconds between samples
grid:
  h: [3, 5, 7, 9, 11]
  v: [1, 2, 3]
