# balance_monitor on Talos for the simulated scene low_friction_wall (config/sim).
# talos.yaml but for what the simulation makes physical: each contact's friction is
# mu / sqrt(2) of the surface it touches (feet 0.7: the ground's mu = 0.98995; hands
# 0.070711: the wall's mu = 0.1), and a hand pushes at most 70 N: what Talos' left arm holds
# in low_friction_wall's posture (palm at (-0.2, 0.6, 1.05)) within its URDF effort limits,
# along the whole path, with the hand's force at any corner of this friction pyramid
# (measured: 113-152 N before a joint reaches 95 % of its limit).
# Candidates: both feet and both hands, each switched by its force-torque sensor.
/**:
  ros__parameters:
    world_frame: world
    input_timeout_s: 0.5
    input_queue_depth: 200   # inputs kept while a node is busy: 400 ms at 500 Hz
    # contact_estimator
    urdf_path: ''            # empty: the URDF comes from robot_description
    fixed_base: false
    contacts:
      names: [left_foot, right_foot, left_hand, right_hand]
      left_foot:
        frame: left_sole_link
        friction: 0.7
        half_length: 0.1     # m, along the sole's x (forward)
        half_width: 0.06
        max_normal_force: 2000.0
        activation: force
        wrench_topic: left_ankle_ft
        force_on_n: 60.0
        force_off_n: 30.0
        min_hold_s: 0.05
      right_foot:
        frame: right_sole_link
        friction: 0.7
        half_length: 0.1
        half_width: 0.06
        max_normal_force: 2000.0
        activation: force
        wrench_topic: right_ankle_ft
        force_on_n: 60.0
        force_off_n: 30.0
        min_hold_s: 0.05
      left_hand:
        # Palm pushing on a surface: the gripper's z axis points back along the forearm, so
        # with the arm stretched towards a wall it is the wall's normal into the robot.
        frame: gripper_left_base_link
        offset_xyz: [0.0, 0.0, -0.05]
        friction: 0.070711
        half_length: 0.03
        half_width: 0.03
        max_normal_force: 70.0
        activation: force
        wrench_topic: left_wrist_ft
        force_on_n: 20.0
        force_off_n: 8.0
        min_hold_s: 0.05
      right_hand:
        frame: gripper_right_base_link
        offset_xyz: [0.0, 0.0, -0.05]
        friction: 0.070711
        half_length: 0.03
        half_width: 0.03
        max_normal_force: 70.0
        activation: force
        wrench_topic: right_wrist_ft
        force_on_n: 20.0
        force_off_n: 8.0
        min_hold_s: 0.05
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
