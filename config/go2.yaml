# balance_monitor on the Unitree Go2 quadruped (URDF: example-robot-data, go2.urdf).
# Candidates: the four point feet, on level ground. A foot's URDF frame turns with its leg
# (its z axis is the shank's), so each contact takes the ground's normal instead
# (surface_normal); the frame sits at the centre of the foot's sphere, which on level ground
# puts the four contacts at one height and leaves the region as it is. No force-torque
# sensors: all four are always active (for walking, give each foot `activation: force` and a
# WrenchStamped `wrench_topic` from your own foot-force estimate).
# Use: ros2 run balance_monitor monitor --ros-args --params-file go2.yaml
/**:
  ros__parameters:
    world_frame: world
    input_timeout_s: 0.5
    # contact_estimator
    urdf_path: ''            # empty: the URDF comes from robot_description
    fixed_base: false
    contacts:
      names: [front_left, front_right, rear_left, rear_right]
      front_left:
        frame: FL_foot
        surface_normal: [0.0, 0.0, 1.0]
        friction: 0.5          # pyramid: rubber on a floor, Coulomb ~0.7, divided by sqrt(2)
        max_normal_force: 500.0
        activation: always
      front_right:
        frame: FR_foot
        surface_normal: [0.0, 0.0, 1.0]
        friction: 0.5
        max_normal_force: 500.0
        activation: always
      rear_left:
        frame: RL_foot
        surface_normal: [0.0, 0.0, 1.0]
        friction: 0.5
        max_normal_force: 500.0
        activation: always
      rear_right:
        frame: RR_foot
        surface_normal: [0.0, 0.0, 1.0]
        friction: 0.5
        max_normal_force: 500.0
        activation: always
    # chebyshev_solver and balance_region
    mass: 0.0                # kg; 0: from robot_description
    gravity: 9.81
    solver: daqp
    radius_tolerance: 0.0001
    # The Chebyshev target and radii at most at this rate, contacts that came, went or moved
    # more than contact_tolerance at once; the margins keep the joint states' rate. 0: a
    # solve for every contact set.
    max_solve_rate: 100.0    # Hz
    precision: 0.001
    contact_tolerance: 0.001
    markers_rate: 30.0
