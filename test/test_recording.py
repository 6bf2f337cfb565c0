# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The recording generator is physically consistent (checked by independent computations)."""

from balance_monitor.bag import recording
from balance_monitor.bag.recording import (default_timeline, generate_frames,
                                           interpolate_waypoints, SceneError, sensor_wrench,
                                           TalosScene, write_recording)
from helpers import REPOSITORY
import numpy as np
import pinocchio as pin
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

pytestmark = pytest.mark.slow

CONFIG = REPOSITORY / 'config' / 'talos.yaml'
GRAVITY = 9.81


@pytest.fixture(scope='module')
def lean_on_wall():
    """Return the scene, its timeline and its frames at 25 Hz."""
    scene = TalosScene(CONFIG)
    timeline = default_timeline(scene)
    return scene, timeline, generate_frames(scene, timeline, 25.0)


def test_contact_wrenches_balance_gravity_inside_friction_and_cop_limits(lean_on_wall):
    scene, _, frames = lean_on_wall
    balanced = [frame for frame in frames if frame.balanced]
    assert 0.8 * len(frames) < len(balanced) < len(frames)   # the end is out of the region
    for frame in balanced[::5]:
        force, moment = np.zeros(3), np.zeros(3)
        for contact in frame.contacts:
            wrench = frame.wrenches[contact.name]
            world_force = contact.rotation @ wrench[:3]
            force += world_force
            moment += contact.rotation @ wrench[3:] + np.cross(
                np.asarray(contact.position_m) - frame.com_m, world_force)
            fx, fy, fz, tx, ty, _ = wrench
            assert fz >= -1e-6
            assert max(abs(fx), abs(fy)) <= contact.friction * fz + 1e-6
            assert abs(tx) <= contact.half_width_m * fz + 1e-6
            assert abs(ty) <= contact.half_length_m * fz + 1e-6
            assert fz <= contact.max_normal_force_n + 1e-6
        np.testing.assert_allclose(force, [0.0, 0.0, scene.mass_kg * GRAVITY], atol=1e-6)
        np.testing.assert_allclose(moment, 0.0, atol=1e-6)


def test_feet_and_hand_stay_on_their_surfaces_and_the_com_follows(lean_on_wall):
    scene, timeline, frames = lean_on_wall
    feet = {name: [] for name in ('left_foot', 'right_foot')}
    hand = []
    for frame in frames:
        by_name = {contact.name: contact for contact in frame.contacts}
        for name, positions in feet.items():
            positions.append(by_name[name].position_m)
        if 'left_hand' in by_name:
            hand.append((by_name['left_hand'].position_m, by_name['left_hand'].rotation))
        target = interpolate_waypoints(timeline, frame.time_s).com_xy_m
        assert np.linalg.norm(frame.com_m[:2] - target) < 2e-3, frame.time_s
    for positions in feet.values():
        assert np.ptp(np.array(positions), axis=0).max() < 1e-4
        assert np.abs(np.array(positions)[:, 2]).max() < 1e-4   # on the ground
    assert len(hand) > 0.5 * len(frames)
    positions = np.array([position for position, _ in hand])
    assert np.ptp(positions, axis=0).max() < 1e-3
    for _, rotation in hand:   # the palm faces the wall: normal -x into the robot
        np.testing.assert_allclose(rotation[:, 2], [-1.0, 0.0, 0.0], atol=1e-3)


def test_sensor_readings_are_the_contact_wrench_seen_from_the_sensor(lean_on_wall):
    scene, _, frames = lean_on_wall
    frame = next(f for f in frames if len(f.contacts) == 3 and f.balanced)
    data = scene.model.createData()
    pin.framesForwardKinematics(scene.model, data, frame.q)
    for contact in frame.contacts:
        reading = sensor_wrench(scene, frame.q, contact, frame.wrenches[contact.name])
        sensor = data.oMf[scene.model.getFrameId({'left_foot': 'leg_left_6_link',
                                                  'right_foot': 'leg_right_6_link',
                                                  'left_hand': 'wrist_left_ft_link'}
                                                 [contact.name])]
        placement = pin.SE3(contact.rotation, np.asarray(contact.position_m))
        # The same wrench, as a pinocchio Force moved from the contact frame to the sensor's.
        expected = sensor.actInv(placement.act(pin.Force(frame.wrenches[contact.name])))
        np.testing.assert_allclose(reading, expected.vector, atol=1e-9)


def test_the_same_seed_writes_the_same_bag(tmp_path):
    scene = TalosScene(CONFIG)
    frames = generate_frames(scene, default_timeline(scene)[:3], 25.0)
    payloads = []
    for name in ('a', 'b'):
        write_recording(tmp_path / name, scene, frames, seed=11)
        with AnyReader([tmp_path / name],
                       default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            payloads.append([(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()])
    assert payloads[0] == payloads[1]
    assert len(payloads[0]) == 1 + 6 * len(frames)


def test_another_robots_file_or_one_without_the_hands_is_refused_naming_why(tmp_path):
    # The G1's file raised IndexError out of pinocchio (a traceback, exit 1).
    g1 = REPOSITORY / 'config' / 'g1.yaml'
    with pytest.raises(SceneError, match=f'^{g1}: the recording needs the candidates '
                                         'left_foot, right_foot, left_hand, right_hand; the '
                                         'file has no left_hand, right_hand$'):
        TalosScene(g1)
    renamed = tmp_path / 'renamed.yaml'
    renamed.write_text(CONFIG.read_text().replace('frame: left_sole_link', 'frame: left_sole',
                                                  1))
    with pytest.raises(SceneError, match=r'this is not a Talos configuration \(contact frames '
                                         r'not in the model: left_foot: left_sole\)$'):
        TalosScene(renamed)


def test_an_interrupted_recording_leaves_no_bag(tmp_path, monkeypatch):
    # Ctrl-C once the bag was written, metadata and all: a whole-looking bag was left, which
    # the next `make-recording` refused and a replay would have read.
    whole = []

    def write_then_fail(path, *arguments, **options):
        write_recording(path, *arguments, **options)
        whole.append((path / 'metadata.yaml').is_file())
        raise RuntimeError('interrupted')

    monkeypatch.setattr(recording, 'write_recording', write_then_fail)
    monkeypatch.setitem(recording.TIMELINES, 'lean_on_wall',
                        lambda scene: default_timeline(scene)[:2])
    with pytest.raises(RuntimeError, match='interrupted'):
        recording.make_recording(tmp_path / 'bag', CONFIG, rate_hz=25.0)
    assert whole == [True]
    assert list(tmp_path.iterdir()) == []   # neither the bag nor its temporary folder
    monkeypatch.undo()
    recording.make_recording(tmp_path / 'bag', CONFIG, 'single_support', rate_hz=25.0)
    assert sorted(path.name for path in tmp_path.iterdir()) == ['bag']
    # The data file named after the bag, not after its temporary folder (once a hidden
    # '.bag.partial-<pid>.mcap' that `ls` did not show).
    written = sorted(path.name for path in (tmp_path / 'bag').iterdir())
    assert written == ['bag.mcap', 'metadata.yaml']


def test_a_recording_goes_into_folders_made_for_it(tmp_path):
    # As rosbags makes a bag's parents: `make-recording out/recording` on a fresh clone.
    recording.make_recording(tmp_path / 'new' / 'bag', CONFIG, 'single_support', rate_hz=25.0)
    assert sorted(path.name for path in (tmp_path / 'new').iterdir()) == ['bag']
    assert (tmp_path / 'new' / 'bag' / 'bag.mcap').is_file()
