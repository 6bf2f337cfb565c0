# Both feet flat on level ground, 0.2 m apart.
name: double_support_flat
mass: 90.0          # kg
gravity: 9.81       # m/s^2, along -z
com_height: 0.9     # m
contacts:
  - name: left_foot
    position: [0.0, 0.1, 0.0]
    orientation: [0, 0, 0, 1]   # x y z w, world from contact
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
