# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor check-config``: the bundled Talos file on the Talos URDF, against pinocchio.

Where the contacts are comes from pinocchio alone (the sole frames' placements, the CoM) and
the region of the feet is the hull of their rectangles' corners (scipy): the command's figures
are checked against those, and every kind of bad input by its message.
"""

import json
import math

from balance_monitor.cli.main import main
from balance_monitor.params.specs import bundled_config
from balance_monitor.robot.robots import robots_directory, TALOS_URDF
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull
import yaml

URDF = robots_directory() / TALOS_URDF
TALOS = bundled_config('talos.yaml')
SOLES = {'left_foot': 'left_sole_link', 'right_foot': 'right_sole_link'}
HALF_LENGTH_M, HALF_WIDTH_M = 0.1, 0.06   # talos.yaml's feet


def pinocchio_talos(joints=None, base=pin.SE3.Identity()):
    """Return the soles' placements and the CoM, base at ``base``, joints at zero but these."""
    model = pin.buildModelFromXML(URDF.read_text(), pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    q[:7] = pin.SE3ToXYZQUAT(base)
    for name, value in (joints or {}).items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    soles = {contact: data.oMf[model.getFrameId(frame)] for contact, frame in SOLES.items()}
    return soles, pin.centerOfMass(model, data, q)


def corners_xy(placement) -> np.ndarray:
    """Return a sole rectangle's corners, horizontal world coordinates [m]."""
    local = np.array([[sx * HALF_LENGTH_M, sy * HALF_WIDTH_M, 0.0]
                      for sx in (-1, 1) for sy in (-1, 1)])
    return (placement.translation + local @ placement.rotation.T)[:, :2]


def signed_distance_m(hull: ConvexHull, point) -> float:
    """Return the distance of a point inside a 2-D hull to its nearest edge (positive inside)."""
    return float(-np.max(hull.equations[:, :2] @ point + hull.equations[:, 2]))


def check(capsys, *arguments) -> tuple:
    """Run the command; return its status, standard output and standard error."""
    status = main(['check-config', *map(str, arguments)])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_the_feet_are_where_pinocchio_puts_them_and_their_region_is_the_soles_hull(capsys):
    status, out, err = check(capsys, TALOS, '--urdf', URDF, '--contacts', 'left_foot',
                             'right_foot', '--json')
    assert status == 0, err
    result = json.loads(out)
    soles, com = pinocchio_talos()
    placed = {item['name']: item for item in result['candidates']}
    assert list(placed) == ['left_foot', 'right_foot', 'left_hand', 'right_hand']
    for contact, placement in soles.items():
        np.testing.assert_allclose(placed[contact]['position'], placement.translation,
                                   atol=1e-12)
        np.testing.assert_allclose(placed[contact]['normal'], placement.rotation[:, 2],
                                   atol=1e-12)
        assert placed[contact]['normal_from_up_deg'] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(result['com'], com, atol=1e-12)
    assert result['analysed'] == ['left_foot', 'right_foot']
    assert result['mass_from_urdf'] and result['warnings'] == []
    hull = ConvexHull(np.vstack([corners_xy(placement) for placement in soles.values()]))
    analysis = result['analysis']
    assert analysis['status'] == 'feasible'
    assert analysis['polygon']['area'] == pytest.approx(hull.volume, abs=1e-3 * 0.5)
    assert analysis['margin']['com'] == pytest.approx(list(com[:2]), abs=1e-9)
    assert analysis['margin']['distance'] == pytest.approx(
        signed_distance_m(hull, com[:2]), abs=analysis['polygon']['precision'] + 1e-9)
    assert analysis['chebyshev']['com'][2] == pytest.approx(com[2], abs=1e-9)


def test_given_joints_move_the_contacts_and_the_com_as_pinocchio_does(capsys):
    joints = {'leg_left_1_joint': 0.3, 'torso_2_joint': 0.4}
    status, out, err = check(capsys, TALOS, '--urdf', URDF, '--json', '--joints',
                             *(f'{name}={value}' for name, value in joints.items()))
    assert status == 0, err
    result = json.loads(out)
    soles, com = pinocchio_talos(joints)
    assert result['joint_positions'] == joints
    status, out, _ = check(capsys, TALOS, '--urdf', URDF)
    assert 'analysed together: left_foot, right_foot, left_hand, right_hand (the ' \
        'force-activated ones as if touching; --contacts picks some)\n' in out
    np.testing.assert_allclose(result['com'], com, atol=1e-12)
    left = next(item for item in result['candidates'] if item['name'] == 'left_foot')
    np.testing.assert_allclose(left['position'], soles['left_foot'].translation, atol=1e-12)
    assert result['analysed'] == ['left_foot', 'right_foot', 'left_hand', 'right_hand']


def test_a_base_pose_given_moves_everything_as_pinocchio_does(capsys):
    # A base that is not level at zero joints (iCub's root link has x backwards): the feet
    # and the CoM move with it, and the region with them, rotated.
    pose = [0.1, -0.2, 1.05, 0.1, 0.3, 1.2]
    status, out, err = check(capsys, TALOS, '--urdf', URDF, '--contacts', 'left_foot',
                             'right_foot', '--json', '--base-pose', *pose)
    assert status == 0, err
    result = json.loads(out)
    base = pin.SE3(pin.rpy.rpyToMatrix(*pose[3:]), np.array(pose[:3]))
    soles, com = pinocchio_talos(base=base)
    assert result['base_xyz'] == pose[:3] and result['base_rpy'] == pose[3:]
    np.testing.assert_allclose(result['com'], com, atol=1e-12)
    placed = {item['name']: item for item in result['candidates']}
    for contact, placement in soles.items():
        np.testing.assert_allclose(placed[contact]['position'], placement.translation,
                                   atol=1e-12)
        np.testing.assert_allclose(placed[contact]['normal'], placement.rotation[:, 2],
                                   atol=1e-12)
        assert placed[contact]['normal_from_up_deg'] == pytest.approx(
            math.degrees(math.acos(placement.rotation[2, 2])), abs=1e-9)
    _, out, _ = check(capsys, TALOS, '--urdf', URDF, '--base-pose', *pose)
    assert out.startswith('talos.yaml: 90.27 kg (URDF); base at (0.1, -0.2, 1.05) m, roll '
                          'pitch yaw (0.1, 0.3, 1.2) rad; joints at zero\n')


def test_a_base_pose_for_a_fixed_base_is_an_error(tmp_path, capsys):
    document = yaml.safe_load(TALOS.read_text())
    document['/**']['ros__parameters']['fixed_base'] = True
    config = tmp_path / 'fixed.yaml'
    config.write_text(yaml.safe_dump(document))
    status, out, err = check(capsys, config, '--urdf', URDF, '--base-pose', 0, 0, 0, 0, 0, 0.5)
    assert (status, out) == (2, '')
    assert err == ('balance-monitor check-config: base pose: the model has a fixed base: it '
                   'takes no base pose\n')


def test_a_joint_given_beyond_its_urdf_limits_is_a_warning(capsys):
    model = pin.buildModelFromXML(URDF.read_text(), pin.JointModelFreeFlyer())
    knee = model.joints[model.getJointId('leg_left_4_joint')].idx_q
    lower, upper = model.lowerPositionLimit[knee], model.upperPositionLimit[knee]
    assert lower <= math.radians(30.0) <= upper < 30.0   # 30 degrees, given as radians
    status, out, err = check(capsys, TALOS, '--urdf', URDF, '--joints', 'leg_left_4_joint=30')
    assert status == 0, err
    assert (f'warning: leg_left_4_joint = 30 rad is outside its URDF limits [{lower:g}, '
            f'{upper:g}] rad (in degrees? --joints takes radians)') in out
    status, out, _ = check(capsys, TALOS, '--urdf', URDF, '--joints', 'leg_left_4_joint=-0.5')
    assert f'warning: leg_left_4_joint = -0.5 rad is outside its URDF limits [{lower:g}, ' \
        f'{upper:g}] rad\n' in out   # -0.5 degrees is too: no hint
    status, out, _ = check(capsys, TALOS, '--urdf', URDF, '--joints',
                           f'leg_left_4_joint={upper}', '--json')
    assert not [warning for warning in json.loads(out)['warnings'] if 'limits' in warning]


def test_a_misspelt_parameter_is_a_warning(tmp_path, capsys):
    config = tmp_path / 'typo.yaml'
    config.write_text(TALOS.read_text().replace('friction: 0.7', 'frition: 0.7', 1))
    status, out, err = check(capsys, config, '--urdf', URDF)
    assert status == 0, err
    assert ('warning: /**: contacts.left_foot.frition: no balance_monitor node has this '
            'parameter (did you mean contacts.left_foot.friction?): ignored\n'
            in out)
    # Where the misspelling makes the file invalid, the warning comes with the error.
    config.write_text(TALOS.read_text().replace('half_width: 0.06', 'half_widht: 0.06', 1))
    status, out, err = check(capsys, config, '--urdf', URDF)
    assert (status, out) == (2, '')
    assert err.splitlines() == [
        f'balance-monitor check-config: warning: {config}: /**: contacts.left_foot.half_widht: '
        'no balance_monitor node has this parameter (did you mean '
        'contacts.left_foot.half_width?): ignored',
        "balance-monitor check-config: parameter 'contacts.left_foot.half_length': half_length "
        'and half_width must be both 0 (point contact) or both positive (surface contact)']


def test_a_com_outside_one_foot_is_a_warning_with_its_distance(capsys):
    status, out, err = check(capsys, TALOS, '--urdf', URDF, '--contacts', 'left_foot')
    soles, com = pinocchio_talos()
    outside_mm = (soles['left_foot'].translation[1] - HALF_WIDTH_M - com[1]) * 1e3
    assert outside_mm > 10.0   # the CoM is between the feet
    assert status == 0, err   # some CoM balances on one foot: not this one
    assert f'warning: the CoM is {outside_mm:.1f} mm outside the region of left_foot' in out
    assert 'left_foot (left_sole_link; force from left_ankle_ft)' in out
    assert 'talos.yaml: feasible (1 contact, m = 90.2722 kg)' in out


def test_a_sole_frame_upside_down_is_named_and_balances_nothing(tmp_path, capsys):
    document = yaml.safe_load(TALOS.read_text())
    contacts = document['/**']['ros__parameters']['contacts']
    contacts['left_foot']['offset_rpy'] = [math.pi, 0.0, 0.0]
    flipped = tmp_path / 'flipped.yaml'
    flipped.write_text(yaml.safe_dump(document))
    status, out, err = check(capsys, flipped, '--urdf', URDF, '--contacts', 'left_foot')
    assert status == 1
    assert ('warning: left_foot: its normal points down (180° from up): is the z axis of '
            'left_sole_link (with the offset) out of the surface into the robot?') in out
    assert err == (f'balance-monitor check-config: {flipped}: infeasible: no CoM position is '
                   'balanced: the region is empty\n')


def test_the_urdf_path_and_mass_parameters_are_taken_from_the_file(tmp_path, capsys):
    document = yaml.safe_load(TALOS.read_text())
    document['/**']['ros__parameters'].update(urdf_path=str(URDF), mass=50.0)
    config = tmp_path / 'talos_50kg.yaml'
    config.write_text(yaml.safe_dump(document))
    plot = tmp_path / 'top.png'
    status, out, err = check(capsys, config, '--contacts', 'left_foot', 'right_foot',
                             '--plot', plot)
    assert status == 0, err
    assert out.startswith('talos_50kg.yaml: 50.00 kg (mass parameter); base at the world '
                          'origin, level; joints at zero\n')
    assert 'talos_50kg.yaml: feasible (2 contacts, m = 50 kg)' in out
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('arguments, message', [
    (['--joints', 'knee=0.2'], 'joints: unknown joint names: knee'),
    (['--joints', 'torso_2_joint=0.1', 'torso_2_joint=0.2'], '--joints: a joint is given twice'),
    (['--contacts', 'left_knee'], 'no candidate contact named left_knee; the candidates: '
     'left_foot, right_foot, left_hand, right_hand'),
    (['--urdf', '/no/such.urdf'], '/no/such.urdf: cannot read the URDF: [Errno 2] No such '
     "file or directory: '/no/such.urdf'"),
    ([], f'{TALOS}: no urdf_path (the nodes take robot_description): give --urdf FILE'),
])
def test_bad_input_exits_2_with_one_line_naming_it(capsys, arguments, message):
    if '--urdf' not in arguments and arguments:
        arguments = ['--urdf', str(URDF), *arguments]
    status, out, err = check(capsys, TALOS, *arguments)
    assert (status, out) == (2, '')
    assert err == f'balance-monitor check-config: {message}\n'


def test_an_unknown_joint_given_is_an_error_even_where_joint_states_may_name_them(tmp_path,
                                                                                  capsys):
    document = yaml.safe_load(TALOS.read_text())
    document['/**']['ros__parameters']['ignore_unknown_joints'] = True
    config = tmp_path / 'lenient.yaml'
    config.write_text(yaml.safe_dump(document))
    status, out, err = check(capsys, config, '--urdf', URDF, '--joints', 'knee=0.2')
    assert (status, out) == (2, '')
    assert err == 'balance-monitor check-config: joints: unknown joint names: knee\n'


def test_another_robots_file_names_the_frames_the_urdf_lacks(capsys):
    status, out, err = check(capsys, bundled_config('g1.yaml'), '--urdf', URDF)
    assert (status, out) == (2, '')
    assert err == ('balance-monitor check-config: contact frames not in the model: left_foot: '
                   'left_ankle_roll_link, right_foot: right_ankle_roll_link\n')


@pytest.mark.parametrize('joint, reason', [('torso_2_joint', 'expected NAME=VALUE'),
                                           ('torso_2_joint=nan', 'torso_2_joint: expected a '
                                            "finite number, got 'nan'")])
def test_a_joint_that_is_not_a_name_and_a_number_is_a_usage_error(capsys, joint, reason):
    with pytest.raises(SystemExit) as exit_info:
        main(['check-config', str(TALOS), '--urdf', str(URDF), '--joints', joint])
    assert exit_info.value.code == 2
    assert reason in capsys.readouterr().err
