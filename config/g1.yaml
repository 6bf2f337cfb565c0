# balance_monitor on the Unitree G1 humanoid (URDF: example-robot-data, g1_29dof_rev_1_0.urdf).
# Candidates: both soles. The G1 has no force-torque sensors, so both are always active: right
# for standing and leaning, wrong in single support. For walking, give each foot
# `activation: force` and a `wrench_topic` from your own contact estimate (WrenchStamped in a
# frame of the URDF, the ground's force on the foot).
# Use: ros2 run balance_monitor monitor --ros-args --params-file g1.yaml
/**:
  ros__parameters:
    world_frame: world
    input_timeout_s: 0.5
    # contact_estimator
    urdf_path: ''            # empty: the URDF comes from robot_description
    fixed_base: false
    contacts:
      names: [left_foot, right_foot]
      left_foot:
        # The sole: the ankle roll link's collision spheres touch the ground 0.035 m below
        # it, from x = -0.05 m (heel) to 0.12 m (toe); the heel's y = +-0.025 m bounds the
        # width. The ankle roll link is level in the zero pose, its z axis up.
        frame: left_ankle_roll_link
        offset_xyz: [0.035, 0.0, -0.035]
        friction: 0.7
        half_length: 0.085   # m, along the foot's x (forward)
        half_width: 0.025
        max_normal_force: 1000.0
        activation: always
      right_foot:
        frame: right_ankle_roll_link
        offset_xyz: [0.035, 0.0, -0.035]
        friction: 0.7
        half_length: 0.085
        half_width: 0.025
        max_normal_force: 1000.0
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
