# Hands pressed on two facing walls with no force ceiling: any internal squeeze is possible,
# so the region is unbounded (reported clipped to +/-10 m).
name: squeeze_between_walls
mass: 60.0
gravity: 9.81
com_height: 1.0
contacts:
  - name: left_hand
    position: [0.0, 0.4, 1.0]
    orientation: [0.7071068, 0, 0, 0.7071068]    # contact z = world -y
    friction: 0.8
    half_length: 0.05
    half_width: 0.05
    max_normal_force: .inf
  - name: right_hand
    position: [0.0, -0.4, 1.0]
    orientation: [-0.7071068, 0, 0, 0.7071068]   # contact z = world +y
    friction: 0.8
    half_length: 0.05
    half_width: 0.05
    max_normal_force: .inf
