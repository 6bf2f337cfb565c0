# Both feet on the ground and the left hand on a vertical wall ahead (normal along -x).
name: hand_on_wall
mass: 90.0
gravity: 9.81
com_height: 0.9
contacts:
  - name: left_foot
    position: [0.0, 0.1, 0.0]
    orientation: [0, 0, 0, 1]
    friction: 0.7
    half_length: 0.10
    half_width: 0.05
    max_normal_force: 1500.0
  - name: right_foot
    position: [0.0, -0.1, 0.0]
    orientation: [0, 0, 0, 1]
    friction: 0.7
    half_length: 0.10
    half_width: 0.05
    max_normal_force: 1500.0
  - name: left_hand
    position: [0.6, 0.3, 1.2]
    orientation: [0, -0.7071068, 0, 0.7071068]   # contact z = world -x
    friction: 0.5
    half_length: 0.05
    half_width: 0.05
    max_normal_force: 300.0
