# Pouring on the KUKA LWR 4+: the robot pours the contents of a held cup into a
# target cup on the table. Query: the target cup's position (x, y) in metres; it may
# move during the pour (simulate-lwr run --schedule). The trajectory carries the held
# cup's centre (x, y, z) and its tilt (rad). 9 demonstrations on the grid below.
format: tsm-task
version: 1
task: pour
duration: 6          # seconds: 2 s approach, then the pour
sampling_step: 0.01
cup_radius: 0.04     # m, the held cup
cup_height: 0.10
fill: 0.05           # m of contents at rest
target_radius: 0.05  # m, the target cup
target_height: 0.08
amount: 1.0          # pour everything
grid:
  x: [0.45, 0.55, 0.65]
  y: [-0.15, 0, 0.15]
