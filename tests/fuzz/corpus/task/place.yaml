# Placing a tool on the KUKA LWR 4+, a pose task: the robot carries a tool from the
# home pose, tilting it on the way, and sets it down on a target turned to the
# target's yaw. Query: the target's position (x, y) in metres and its yaw (rad, about
# the vertical). The trajectory is the flange pose: x, y, z and the quaternion
# qw, qx, qy, qz (the orientation group "tool"), executed with 6-D inverse
# kinematics. 27 demonstrations on the grid below.
format: tsm-task
version: 1
task: place
duration: 3                   # seconds: 2.1 s transfer, then the descent
sampling_step: 0.01
z_high: 0.25                  # m: the transfer's height
z_place: 0.12                 # m: where the tool is set down
tilt: 0.35                    # rad: the largest tilt about x on the way
position_tolerance: 0.01      # m: success needs the final position within it
orientation_tolerance: 0.035  # rad: and the final orientation (2 degrees)
orientation_scale: 0.05       # m/rad: an orientation error's weight in the cost
grid:
  x: [0.45, 0.55, 0.65]
  y: [-0.15, 0, 0.15]
  yaw: [-1.0, 0, 1.0]
