# The seed paper's set: left foot flat, right foot on a 15 degree slope, left hand on a board
# tilted by 45 degrees (normal up and back towards the robot).
name: slope_and_board
mass: 90.0
gravity: 9.81
com_height: 0.85
contacts:
  - name: left_foot
    position: [0.0, 0.12, 0.0]
    orientation: [0, 0, 0, 1]
    friction: 0.7
    half_length: 0.10
    half_width: 0.05
    max_normal_force: 1500.0
  - name: right_foot
    position: [0.25, -0.12, 0.07]
    orientation: [0, -0.1305262, 0, 0.9914449]   # pitch -15 deg: normal tilts to -x
    friction: 0.7
    half_length: 0.10
    half_width: 0.05
    max_normal_force: 1500.0
  - name: left_hand
    position: [0.65, 0.35, 1.0]
    orientation: [0, -0.3826834, 0, 0.9238795]   # pitch -45 deg
    friction: 0.5
    half_length: 0.05
    half_width: 0.04
    max_normal_force: 300.0
