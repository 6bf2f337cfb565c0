# Friction limits the region: Talos stands on flat ground, its left hand pressed on a
# vertical low-friction wall to its left (mu = 0.1), and the CoM is driven forward past the
# toes. Beyond the soles' front edge only the hand's friction along the wall holds the robot
# back (both feet stay loaded on their toes): the static region reaches past the toes by
# mu_hand * F_max * h / (m g) (~6 mm with the monitor's mu / sqrt(2), ~8 mm with the wall's
# mu), and at that edge the hand slides forward along the wall.
#
# The hand: palm at (-0.2, 0.6, 1.05), beside the shoulder rather than in front of it (at
# x = 0 the arm saturates arm_left_2/3 from ~66 N on, and then pushes along its own axis,
# which takes more friction than the wall has), its yaw about the wall's normal left to the
# IK (a fixed yaw twists the wrist into a posture that holds ~30 N). The monitor's ceiling
# of the hand's normal force is 70 N (talos_low_friction_wall.yaml): measured along the
# whole path in this posture (joint torques of gravity and of the hand's force at any corner
# of the monitor's friction pyramid, against the URDF's effort limits), the arm holds
# 113-152 N before a joint reaches 95 % of its limit; the controller presses the hand at
# most that hard, and no arm joint passes 70 % of its limit before the fall.
#
# The CoM starts 6 cm forward (inside the soles) and moves at 1 cm/s: the hand's force
# control (an admittance, ~0.25 s) must follow the force the distribution asks of it near
# the edge, where the margin between the monitor's pyramid and the wall's friction is ~1 N.
duration: 8.0
timestep: 0.001
control_divisor: 10
settle_time: 1.0
monitor_config: talos_low_friction_wall.yaml   # feet 0.7, hands 0.070711 = 0.1 / sqrt(2)
environment:
  - name: ground
    shape: plane
    position: [0.0, 0.0, 0.0]
    rpy: [0.0, 0.0, 0.0]
    size: [5.0, 5.0, 0.1]
    friction: 0.98995
  - name: wall              # vertical, its face at y = 0.6 facing the robot (-y)
    shape: box
    position: [0.0, 0.65, 1.0]
    rpy: [1.570796, 0.0, 0.0]
    size: [1.0, 1.0, 0.05]
    friction: 0.1
posture:
  arm_left_2_joint: 1.2
contacts:
  left_foot: {surface: ground, position: [0.0, 0.1, 0.0], yaw: 0.0}
  right_foot: {surface: ground, position: [0.0, -0.1, 0.0], yaw: 0.0}
  left_hand: {surface: wall, position: [-0.2, 0.6, 1.05], preload: 40.0}
com: [0.06, 0.0, 0.86]
motion:
  speed: 0.01
  waypoints: [[0.2, 0.0, 0.86]]
  track_target: false
