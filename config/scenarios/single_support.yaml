# One foot flat on level ground: the region is the foot's rectangle.
name: single_support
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
