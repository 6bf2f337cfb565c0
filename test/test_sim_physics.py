# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The simulation's physics: model agreement, contacts, sensors, scenes that fall or stand.

Every property is read from MuJoCo's own state (masses, contact forces, site poses), never
from the controller's intent. Scenes are short and MuJoCo is deterministic: no sleeps, no
retries. Tests that simulate more than ~2 s are marked ``slow``.
"""

import dataclasses
import math
from pathlib import Path

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.contact import Contact
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.core.wrench_cone import wrench_cone
from balance_monitor.robot.robots import talos_urdf
from balance_monitor.sim import FallCause, load_scene, SceneError, Simulation
from balance_monitor.sim.robot import build_mujoco_spec, PinocchioRobot, rotation_rpy
from balance_monitor.sim.scene import Noise
import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yaml

REPOSITORY = Path(__file__).resolve().parents[1]
SCENES = REPOSITORY / 'config' / 'sim'
GRAVITY = 9.81


@pytest.fixture(scope='module')
def flat_scene():
    """Return the flat_tip scene."""
    return load_scene(SCENES / 'flat_tip.yaml')


@pytest.fixture(scope='module')
def flat_sim(flat_scene):
    """Return flat_tip, settled (shared: tests only read it, or step it at t < 0.5 s)."""
    return Simulation(flat_scene)


def test_mujoco_mass_and_com_match_pinocchio(flat_scene):
    urdf = talos_urdf()
    spec = build_mujoco_spec(urdf, flat_scene.contact_geometries, flat_scene.surfaces, 0.001)
    model = spec.compile()
    data = mujoco.MjData(model)
    reference = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    mass = sum(inertia.mass for inertia in reference.inertias)
    assert model.body_mass.sum() == pytest.approx(mass, rel=1e-3)
    assert mass == pytest.approx(90.27, abs=0.01)
    # A free joint: the robot is not welded to the world.
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body_jntnum[model.jnt_bodyid[0]] == 1
    # The neutral pose of both, base at the origin.
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0
    mujoco.mj_forward(model, data)
    com = pin.centerOfMass(reference, reference.createData(), pin.neutral(reference))
    root = model.jnt_bodyid[0]
    assert np.linalg.norm(data.subtree_com[root] - com) < 1e-3


def test_only_contact_boxes_touch_the_world(flat_sim):
    model = flat_sim.model
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.timestep <= 1e-3
    names = {model.geom(index).name for index in range(model.ngeom)}
    robot_geoms = [index for index in range(model.ngeom) if model.geom_bodyid[index] != 0]
    assert {model.geom(index).name for index in robot_geoms} == {
        f'contact_{geometry.name}' for geometry in flat_sim.scene.contact_geometries}
    world_geoms = [index for index in range(model.ngeom) if index not in robot_geoms]
    # Robot geoms never collide with each other, only with the environment's.
    assert not model.geom_conaffinity[robot_geoms].any()
    assert model.geom_contype[robot_geoms].all()
    assert not model.geom_contype[world_geoms].any()
    assert model.geom_conaffinity[world_geoms].all()
    assert {'ground'} <= names
    # The soles are the configured rectangles, their face on the sole frame.
    left = model.geom('contact_left_foot').id
    assert model.geom_size[left][:2] == pytest.approx([0.1, 0.06])
    data = flat_sim.data
    site = model.site('contact_left_foot').id
    rotation = data.site_xmat[site].reshape(3, 3)
    face = data.geom_xpos[left] - rotation[:, 2] * model.geom_size[left][2]
    assert np.linalg.norm(face - data.site_xpos[site]) < 1e-9


def test_standing_robot_carries_its_weight_on_its_feet(flat_sim):
    sim = flat_sim
    frame = sim.sensors()
    mass = sim.robot.mass_kg
    assert set(frame.wrenches) == {'left_ankle_ft', 'right_ankle_ft', 'left_wrist_ft',
                                   'right_wrist_ft'}
    assert frame.wrenches['left_ankle_ft'].frame_id == 'leg_left_6_link'
    assert frame.wrenches['right_wrist_ft'].frame_id == 'wrist_right_ft_link'
    total = np.zeros(3)
    for topic in ('left_ankle_ft', 'right_ankle_ft'):
        body = sim.model.body(frame.wrenches[topic].frame_id).id
        total += sim.data.xmat[body].reshape(3, 3) @ frame.wrenches[topic].force_n
        # Each foot carries about half, pushing up along the sole's normal (the sensor's z).
        assert frame.wrenches[topic].force_n[2] == pytest.approx(mass * GRAVITY / 2, rel=0.05)
    assert total == pytest.approx([0.0, 0.0, mass * GRAVITY], abs=0.01 * mass * GRAVITY)
    assert not frame.wrenches['left_wrist_ft'].force_n.any()
    # The CoM over the feet's centre, the base pose is a unit quaternion.
    assert np.linalg.norm(sim.measured_com_m[:2] - sim.scene.com_m[:2]) < 2e-3
    assert np.linalg.norm(frame.base_orientation_xyzw) == pytest.approx(1.0)
    assert len(frame.joint_names) == len(frame.joint_positions_rad) == 32


def test_sensor_torque_is_taken_about_the_sensor_frame(flat_sim):
    sim = flat_sim
    wrench = sim.sensors().wrenches['left_ankle_ft']
    # The ankle frame is 0.107 m above the sole: the sole's centre of pressure (x, y), from
    # the torque and the force in that frame, lies inside the sole.
    cop = np.array([-wrench.torque_nm[1], wrench.torque_nm[0]]) / wrench.force_n[2]
    assert np.all(np.abs(cop) < [0.1, 0.06])


def test_standing_still_no_fall_and_contacts_do_not_creep(flat_scene):
    sim = Simulation(dataclasses.replace(flat_scene, waypoints_m=np.zeros((0, 3))))
    start = {name: pose[0] for name, pose in sim.contact_frames().items()}
    sim.run_until(0.5)
    assert sim.fall is None
    for name, (position, _) in sim.contact_frames().items():
        assert np.linalg.norm(position - start[name]) < 2e-4


def test_commanded_com_moves_at_the_scene_speed(flat_scene):
    sim = Simulation(flat_scene)
    start = sim.commanded_com_m.copy()
    sim.run_until(0.5)
    moved = sim.commanded_com_m - start
    assert moved[1] == pytest.approx(flat_scene.speed_mps * 0.5, rel=0.1)
    assert abs(moved[0]) < 1e-3
    # The measured CoM follows within a few millimetres (quasi-static).
    assert np.linalg.norm(sim.measured_com_m[:2] - sim.commanded_com_m[:2]) < 5e-3


def test_sensor_noise_is_deterministic_for_a_seed(flat_scene):
    noisy = dataclasses.replace(flat_scene, noise=Noise(seed=7, base_position_m=0.001,
                                                        force_n=2.0, torque_nm=0.1))
    first, second = Simulation(noisy), Simulation(noisy)
    one, two = first.sensors(), second.sensors()
    assert np.array_equal(one.base_position_m, two.base_position_m)
    assert np.array_equal(one.wrenches['left_ankle_ft'].force_n,
                          two.wrenches['left_ankle_ft'].force_n)
    truth = first.data.qpos[:3]
    assert 0.0 < np.linalg.norm(one.base_position_m - truth) < 0.01


def _write_scene(tmp_path, name, change):
    document = yaml.safe_load((SCENES / 'slope_wall.yaml').read_text())
    change(document)
    document['monitor_config'] = str(REPOSITORY / 'config' / 'talos.yaml')
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document))
    return path


def test_bad_scene_names_file_and_field(tmp_path):
    def short_size(document):
        document['environment'][1]['size'] = [0.3, 0.1]

    path = _write_scene(tmp_path, 'slope_wall.yaml', short_size)
    with pytest.raises(SceneError) as error:
        load_scene(path)
    assert str(error.value) == 'slope_wall.yaml: environment[1].size: expected 3 numbers, ' \
        'got 2'
    assert '\n' not in str(error.value)


@pytest.mark.parametrize('change, message', [
    (lambda d: d.update(timestep=0.002), 'timestep: expected'),
    (lambda d: d.update(colour='red'), 'colour: unknown key'),
    (lambda d: d.pop('com'), 'com: missing'),
    (lambda d: d['motion'].update(speed=0.1), 'motion.speed: expected'),
    (lambda d: d['contacts']['left_hand'].update(surface='roof'),
     "contacts.left_hand.surface: no environment geom 'roof'"),
    (lambda d: d['environment'][2].update(friction=0.5),
     'contacts.left_hand.surface: talos.yaml gives left_hand friction 0.5, expected 0.3536'),
    (lambda d: d['contacts'].update(nose={'surface': 'wall', 'position': [0, 0, 0]}),
     'contacts.nose: not a contact of talos.yaml'),
])
def test_invalid_fields_raise_scene_error(tmp_path, change, message):
    with pytest.raises(SceneError, match=message.replace('(', r'\(').replace('.', r'\.')):
        load_scene(_write_scene(tmp_path, 'scene.yaml', change))


def test_unreadable_scene_raises_scene_error(tmp_path):
    with pytest.raises(SceneError, match='missing.yaml: cannot read'):
        load_scene(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('duration: [1\n')
    with pytest.raises(SceneError, match='bad.yaml: not YAML'):
        load_scene(bad)


def test_shipped_scenes_load_with_monitor_friction_inside_the_cone():
    for path in sorted(SCENES.glob('*.yaml')):
        if path.stem.startswith('talos_'):
            continue
        scene = load_scene(path)
        assert scene.duration_s <= 20.0
        for placement in scene.contacts:
            mu = scene.surface(placement.surface).friction
            pyramid = scene.geometry(placement.name).friction
            # The pyramid's corner |fx| = |fy| = pyramid fz lies inside Coulomb's cone of mu.
            assert math.hypot(pyramid, pyramid) <= mu + 1e-3


def test_unreachable_contact_raises(tmp_path):
    def far(document):
        document['contacts']['left_hand']['position'] = [0.0, 0.6, 2.0]

    with pytest.raises(SceneError, match='contacts.left_hand: the IK cannot reach it'):
        Simulation(load_scene(_write_scene(tmp_path, 'far.yaml', far)))


def test_unknown_posture_joint_raises(tmp_path):
    def typo(document):
        document['posture'] = {'arm_left_9_joint': 0.3}

    with pytest.raises(SceneError, match='typo.yaml: posture.arm_left_9_joint: not a joint'):
        Simulation(load_scene(_write_scene(tmp_path, 'typo.yaml', typo)))


def test_robot_that_does_not_settle_raises(tmp_path):
    def leaning(document):
        # The CoM 25 cm left, past the left sole, and no hand on the wall: the robot cannot
        # stand in this posture.
        document['com'] = [0.0, 0.25, 0.86]
        document.pop('posture')
        del document['contacts']['left_hand']

    with pytest.raises(SceneError, match='does not settle in its initial posture'):
        Simulation(load_scene(_write_scene(tmp_path, 'leaning.yaml', leaning)))


def _sole_outer_edge_y(sim, contact):
    """Return the world y of a flat sole's outer (+y) edge [m]."""
    site = sim.model.site(f'contact_{contact}').id
    position = sim.data.site_xpos[site]
    rotation = sim.data.site_xmat[site].reshape(3, 3)
    half_width = sim.scene.geometry(contact).half_width_m
    return position[1] + abs(rotation[1, 1]) * half_width


def test_flat_tip_tips_over_the_sole_edge(flat_scene):
    sim = Simulation(flat_scene)
    edge = _sole_outer_edge_y(sim, 'left_foot')
    region_edge = _region_edge_y(sim)
    fall = sim.run_until(flat_scene.duration_s, stop_on_fall=True)
    assert fall is not None
    # The robot turns about the left sole's outer edge, the right sole first past the tip
    # angle: decided once the measured CoM has passed that edge, where the static region
    # (the feet's hull) ends, and within 2 cm of it.
    assert (fall.cause, fall.contact) == (FallCause.TIP, 'right_foot')
    assert abs(edge - region_edge) < 0.002
    assert region_edge < sim.measured_com_m[1] < region_edge + 0.02
    # It does fall: the left sole turns past the tip angle soon after.
    sim.run_until(fall.time_s + 0.5)
    rotation = sim.data.site_xmat[sim.model.site('contact_left_foot').id].reshape(3, 3)
    assert math.degrees(math.acos(min(1.0, rotation[2, 2]))) > 2.0
    tip = [event for event in sim.events if event.cause == FallCause.TIP]
    assert {event.contact for event in tip} == {'left_foot', 'right_foot'}
    assert all(event.time_s < fall.time_s + 0.5 for event in tip)


def test_contact_forces_obey_coulomb_with_the_surface_friction():
    sim = Simulation(load_scene(SCENES / 'slope_wall.yaml'))
    model, data = sim.model, sim.data
    force = np.zeros(6)
    touching = set()
    for index in range(data.ncon):
        contact = data.contact[index]
        surface, limb = model.geom(contact.geom1).name, model.geom(contact.geom2).name
        mu = sim.scene.surface(surface).friction
        # The environment's friction is the contact's (priority), the cone elliptic.
        assert contact.friction[0] == pytest.approx(mu)
        mujoco.mj_contactForce(model, data, index, force)
        assert force[0] > 0.0
        assert math.hypot(force[1], force[2]) <= mu * force[0] * (1.0 + 1e-6)
        # Stiff contacts: penetration below a millimetre under Talos' weight.
        assert contact.dist > -1e-3
        touching.add(limb)
    assert touching == {'contact_left_foot', 'contact_right_foot', 'contact_left_hand'}


def _monitor_contacts(sim):
    """Return the active contacts as the monitor's core sees them (measured frames)."""
    scene = sim.scene
    return [Contact(name, tuple(position), tuple(orientation), scene.geometry(name).friction,
                    scene.geometry(name).half_length_m, scene.geometry(name).half_width_m,
                    scene.geometry(name).max_normal_force_n)
            for name, (position, orientation) in sim.contact_frames().items()]


def _region_edge_y(sim, x_m=0.0):
    """Return the static region's largest y at x (the settled contacts) [m]."""
    polygon = PolygonComputer().compute(_monitor_contacts(sim), sim.robot.mass_kg, GRAVITY)
    inside = [y for y in np.linspace(0.0, 0.6, 601)
              if (signed_distance_m(polygon, (x_m, y)) or -1.0) >= 0.0]
    return max(inside)


def _local_wrenches(sim):
    """Return the feed-forward's wrenches at the commanded posture, each in its contact frame."""
    controller = sim.controller
    controller.feed_forward(sim.q_command)
    wrenches = {}
    for task in controller.tasks:
        rotation = controller.data.oMf[controller.robot.frame_id(f'contact_{task.name}')].rotation
        wrenches[task.name] = rotation.T @ controller.desired_force_n[task.name]
    return wrenches


def test_feed_forward_lies_in_the_monitor_cones_and_prefers_the_feet():
    sim = Simulation(load_scene(SCENES / 'low_friction_wall.yaml'))
    controller = sim.controller
    model, data, q = controller.model, controller.data, sim.q_command
    torques = controller.feed_forward(q)
    assert controller.distribution_feasible
    # The forces balance the weight: the base's linear rows of the dynamics (the angular
    # rows need the moments too: the base wrench check of the core's equilibrium model).
    gravity = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    base = np.zeros(3)
    for task in controller.tasks:
        frame = controller.robot.frame_id(f'contact_{task.name}')
        jacobian = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL)
        base += jacobian[:3, :3].T @ (data.oMf[frame].rotation.T
                                      @ controller.desired_force_n[task.name])
    assert torques.shape == (model.nv - 6,)
    # Each wrench inside the monitor's cone (its parameter file's friction, rectangle and
    # ceiling), built by the core as the monitor builds it.
    for name, wrench in controller.desired_wrenches.items():
        assert wrench_cone(_cone_contact(sim, name)).contains(wrench, tolerance=1e-6)
    # The feet hold the robot: the hand presses its preload and needs no friction.
    hand = _local_wrenches(sim)['left_hand']
    assert hand[2] == pytest.approx(sim.scene.contacts[2].preload_n, abs=1.0)
    assert math.hypot(hand[0], hand[1]) < 0.5
    assert np.abs(gravity[:3] - base).max() < 1e-6 * sim.robot.mass_kg * GRAVITY


def test_feed_forward_falls_back_to_least_squares_outside_the_region(flat_scene):
    sim = Simulation(flat_scene)
    controller = sim.controller
    # The IK's posture with the CoM 5 cm beyond the left sole's outer edge (y = 0.145).
    q = controller.solve(sim.q_command.copy(), np.array([0.0, 0.2, 0.86]), iterations=400)
    assert sim.robot.com_m(q)[1] > 0.16
    controller.feed_forward(q)
    assert not controller.distribution_feasible
    # Least squares balances gravity with wrenches that some sole cannot give.
    outside = [name for name, wrench in controller.desired_wrenches.items()
               if not wrench_cone(_cone_contact(sim, name)).contains(wrench)]
    assert outside


def _cone_contact(sim, name):
    """Return a contact with the monitor's cone parameters of a candidate (pose irrelevant)."""
    geometry = sim.scene.geometry(name)
    return Contact(name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), geometry.friction,
                   geometry.half_length_m, geometry.half_width_m, geometry.max_normal_force_n)


@pytest.mark.parametrize('scene_name', ['low_friction_wall', 'slope_wall'])
def test_hand_ceiling_is_within_the_arm_effort_limits(scene_name):
    """The monitor's max_normal_force of the hand is what the arm pushes, posture as settled."""
    sim = Simulation(load_scene(SCENES / f'{scene_name}.yaml'))
    robot = sim.robot
    model, data, q = robot.model, robot.model.createData(), sim.q_command
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    frame = robot.frame_id('contact_left_hand')
    jacobian = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL)
    geometry = sim.scene.geometry('left_hand')
    arm = [robot.v_index[name] for name in robot.joint_names if name.startswith('arm_left')]
    effort = model.effortLimit[arm]
    ceiling, mu = geometry.max_normal_force_n, geometry.friction
    # The ceiling along the normal, with any tangential force of the monitor's pyramid.
    for tangential in ([0.0, 0.0], [mu, 0.0], [-mu, 0.0], [0.0, mu], [0.0, -mu]):
        force = ceiling * np.array([tangential[0], tangential[1], 1.0])
        torques = gravity[arm] - jacobian[:3, arm].T @ force
        assert np.all(np.abs(torques) < 0.95 * effort), (tangential, torques / effort)


@pytest.mark.slow
def test_slope_wall_loses_the_far_foot_at_the_region_edge():
    wall = Simulation(load_scene(SCENES / 'slope_wall.yaml'))
    wall_edge = _region_edge_y(wall)
    wall_fall = wall.run_until(wall.scene.duration_s, stop_on_fall=True)
    assert wall_fall is not None
    # Geometry: the far foot lifts (it slides, separates and tips within ~50 ms), the CoM
    # well past the left foot toward the wall, at the edge of the static region.
    assert wall_fall.contact == 'right_foot'
    assert wall.measured_com_m[1] > _sole_outer_edge_y(wall, 'left_foot') + 0.05
    assert abs(wall.measured_com_m[1] - wall_edge) < 0.02


def _region_edge_x(sim, friction_scale=1.0):
    """Return the static region's largest x at y = 0 (the settled contacts) [m]."""
    contacts = [Contact(contact.name, contact.position_m, contact.orientation_xyzw,
                        contact.friction * friction_scale, contact.half_length_m,
                        contact.half_width_m, contact.max_normal_force_n)
                for contact in _monitor_contacts(sim)]
    polygon = PolygonComputer().compute(contacts, sim.robot.mass_kg, GRAVITY)
    inside = [x for x in np.linspace(0.0, 0.2, 2001)
              if (signed_distance_m(polygon, (x, 0.0)) or -1.0) >= 0.0]
    return max(inside)


@pytest.mark.slow
def test_low_friction_wall_hand_slips_at_the_friction_limit():
    sim = Simulation(load_scene(SCENES / 'low_friction_wall.yaml'))
    # The monitor's region (the wall's mu / sqrt(2)) and the physical one (mu) reach past
    # the toes (x = 0.1) by the hand's friction only.
    edge = _region_edge_x(sim)
    physical_edge = _region_edge_x(sim, math.sqrt(2.0))
    toes = 0.1
    assert toes < edge < physical_edge < toes + 0.02
    fall = sim.run_until(sim.scene.duration_s, stop_on_fall=True)
    assert fall is not None
    assert (fall.cause, fall.contact) == (FallCause.SLIP, 'left_hand')
    # Friction, not geometry: both feet still carry the robot on their toes.
    forces = sim.normal_forces_n()
    assert min(forces['left_foot'], forces['right_foot']) > 100.0
    # The hand slides once the CoM is past the monitor's edge, before it is 1 cm past the
    # physical one.
    com_x = sim.measured_com_m[0]
    assert edge < com_x < physical_edge + 0.01


@pytest.mark.slow
def test_slope_wall_track_stands_at_the_chebyshev_target():
    scene = load_scene(SCENES / 'slope_wall_track.yaml')
    sim = Simulation(scene)
    solver = ChebyshevSolver()
    reference = sim.measured_com_m

    result = solver.solve(_monitor_contacts(sim), sim.robot.mass_kg, GRAVITY, reference)
    assert result.ok
    target = result.com_target_m
    while sim.time_s < scene.duration_s:
        sim.set_com_target(target)
        for _ in range(100):
            sim.step()
    assert sim.fall is None
    assert np.linalg.norm(sim.measured_com_m[:2] - target[:2]) < 3e-3
    forces = sim.normal_forces_n()
    assert set(forces) == {'left_foot', 'right_foot', 'left_hand'}
    assert min(forces.values()) > 10.0


def test_rotation_rpy_is_the_urdf_convention():
    rotation = rotation_rpy((0.0, -math.radians(15.0), 0.0))
    # Pitched by -15 degrees about y, the slope's normal leans back: it rises forward.
    assert rotation[:, 2] == pytest.approx([-math.sin(math.radians(15)), 0.0,
                                            math.cos(math.radians(15))])


def test_pinocchio_robot_has_the_contact_frames(flat_scene):
    robot = PinocchioRobot(talos_urdf(), flat_scene.contact_geometries)
    data = robot.model.createData()
    q = pin.neutral(robot.model)
    pin.framesForwardKinematics(robot.model, data, q)
    hand = data.oMf[robot.frame_id('contact_left_hand')]
    gripper = data.oMf[robot.frame_id('gripper_left_base_link')]
    assert hand.translation == pytest.approx(gripper.translation - 0.05 * gripper.rotation[:, 2])
