# The seed paper's scene: the left foot on a 15 degree slope (toes up), the right foot on flat
# ground, the left hand pushing on a vertical wall to the left. The CoM is driven past the
# left foot toward the wall until a contact is lost, at 2 cm/s: the far foot comes off at
# the region's edge, and at 3 cm/s the margin is 5 mm only 0.17 s before that edge.
# The hand: palm at (-0.2, 0.6, 1.05), beside the shoulder (in front of it, at x = 0, the arm
# saturates from ~66 N on); the monitor's ceiling of its normal force, 35 N
# (talos_wall.yaml), is what the arm holds along the whole path with the hand's force at any
# corner of the monitor's friction pyramid; the preload is under it.
duration: 14.0
timestep: 0.001
control_divisor: 10
settle_time: 1.0
monitor_config: talos_wall.yaml   # feet 0.7 = 0.98995 / sqrt(2), hands 0.5 = 0.70711 / sqrt(2)
environment:
  - name: ground
    shape: plane
    position: [0.0, 0.0, 0.0]
    rpy: [0.0, 0.0, 0.0]
    size: [5.0, 5.0, 0.1]
    friction: 0.98995
  - name: slope             # 15 degrees about y, rising forward; top face through (0, 0.1, 0.05)
    shape: box
    position: [0.012941, 0.1, 0.001704]
    rpy: [0.0, -0.261799, 0.0]
    size: [0.3, 0.1, 0.05]
    friction: 0.98995
  - name: wall              # vertical, its face at y = 0.6 facing the robot (-y)
    shape: box
    position: [0.0, 0.65, 1.0]
    rpy: [1.570796, 0.0, 0.0]
    size: [1.0, 1.0, 0.05]
    friction: 0.70711
posture:
  arm_left_2_joint: 1.2
contacts:
  left_foot: {surface: slope, position: [0.0, 0.1, 0.05], yaw: 0.0}
  right_foot: {surface: ground, position: [0.0, -0.1, 0.0], yaw: 0.0}
  left_hand: {surface: wall, position: [-0.2, 0.6, 1.05], preload: 30.0}   # under the 35 N ceiling
com: [0.0, 0.0, 0.86]
motion:
  speed: 0.02
  waypoints: [[0.0, 0.45, 0.86]]
  track_target: false
