# A hand on a vertical wall and nothing else: friction cannot hold the weight, and nothing
# balances the wall's push. No CoM is balanced.
name: infeasible_wall_only
mass: 90.0
gravity: 9.81
com_height: 0.9
contacts:
  - name: left_hand
    position: [0.6, 0.3, 1.2]
    orientation: [0, -0.7071068, 0, 0.7071068]
    friction: 0.5
    half_length: 0.05
    half_width: 0.05
    max_normal_force: 300.0
