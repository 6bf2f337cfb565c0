# Double support on flat ground; the CoM is driven sideways, slowly, until Talos tips over
# the outer edge of its left sole (the monitor's region is the feet's hull, friction does
# not limit it).
duration: 10.0
timestep: 0.001
control_divisor: 10
settle_time: 1.0
monitor_config: ../talos.yaml   # feet friction 0.7 = 0.98995 / sqrt(2)
environment:
  - name: ground
    shape: plane
    position: [0.0, 0.0, 0.0]
    rpy: [0.0, 0.0, 0.0]
    size: [5.0, 5.0, 0.1]
    friction: 0.98995
contacts:
  left_foot: {surface: ground, position: [0.0, 0.085, 0.0], yaw: 0.0}
  right_foot: {surface: ground, position: [0.0, -0.085, 0.0], yaw: 0.0}
com: [0.0, 0.0, 0.87]
motion:
  speed: 0.03
  waypoints: [[0.0, 0.3, 0.87]]
  track_target: false
