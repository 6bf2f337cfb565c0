# A quadruped-like stance on four point feet (no moment at any contact).
name: point_contacts
mass: 30.0
gravity: 9.81
com_height: 0.45
contacts:
  - {name: front_left, position: [0.3, 0.15, 0.0], orientation: [0, 0, 0, 1], friction: 0.6,
     half_length: 0.0, half_width: 0.0, max_normal_force: 400.0}
  - {name: front_right, position: [0.3, -0.15, 0.0], orientation: [0, 0, 0, 1], friction: 0.6,
     half_length: 0.0, half_width: 0.0, max_normal_force: 400.0}
  - {name: hind_left, position: [-0.3, 0.15, 0.0], orientation: [0, 0, 0, 1], friction: 0.6,
     half_length: 0.0, half_width: 0.0, max_normal_force: 400.0}
  - {name: hind_right, position: [-0.3, -0.15, 0.0], orientation: [0, 0, 0, 1], friction: 0.6,
     half_length: 0.0, half_width: 0.0, max_normal_force: 400.0}
