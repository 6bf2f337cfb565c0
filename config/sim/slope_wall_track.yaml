# slope_wall's contacts (the left foot on a 15 degree slope, the right foot on flat ground,
# the left hand on a vertical wall), but the CoM tracks the monitor's com_target
# (Simulation.set_com_target) at the motion's speed instead of waypoints: Talos must stand
# for the whole duration.
duration: 12.0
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
  speed: 0.03
  waypoints: []
  track_target: true
