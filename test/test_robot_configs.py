# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The bundled configurations of other robots, each standing on what it describes.

The Unitree G1 on its soles and the Go2 on its four point feet, placed with pinocchio alone
and checked against the hull of what touches the ground (scipy): contacts, region, margin.
"""

import math
from xml.etree import ElementTree

from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import bundled_config
from balance_monitor.pipeline.pipeline import Pipeline
from balance_monitor.robot.robots import robots_directory
from msg_conversions.common import header, Stamp
from msg_conversions.contacts import read_contacts
from msg_conversions.factory import RosbagsFactory
from msg_conversions.serialized import read_float64
import numpy as np
import pinocchio as pin
import pytest
from rosbags.typesys import get_typestore, Stores
from scipy.spatial import ConvexHull

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FACTORY = RosbagsFactory(TYPESTORE)

G1_URDF = 'g1_description/urdf/g1_29dof_rev_1_0.urdf'


def sole_points(urdf: str, link: str) -> np.ndarray:
    """Return the lowest points of a link's collision spheres, in the link's frame [m]."""
    element = next(item for item in ElementTree.fromstring(urdf).iter('link')
                   if item.get('name') == link)
    points = []
    for collision in element.iter('collision'):
        centre = [float(value) for value in collision.find('origin').get('xyz').split()]
        radius = float(collision.find('geometry/sphere').get('radius'))
        points.append([centre[0], centre[1], centre[2] - radius])
    return np.array(points)


def standing(parameters: dict, urdf: str, model: pin.Model, q: np.ndarray) -> tuple:
    """
    Feed a pipeline a robot at rest in configuration ``q`` (its base at q[:7], level).

    :return: the pipeline and the outputs of the joint state, by topic.
    """
    pipeline = Pipeline(FACTORY, parameters)
    pipeline.feed('robot_description', FACTORY.make('std_msgs/msg/String', data=urdf))
    stamp = header(FACTORY, Stamp(1, 0), 'world')
    x, y, z = (float(value) for value in q[:3])
    pose = FACTORY.make('geometry_msgs/msg/Pose', position=FACTORY.make(
        'geometry_msgs/msg/Point', x=x, y=y, z=z), orientation=FACTORY.make(
        'geometry_msgs/msg/Quaternion', x=0.0, y=0.0, z=0.0, w=1.0))
    pipeline.feed('base_pose', bytes(TYPESTORE.serialize_cdr(FACTORY.make(
        'geometry_msgs/msg/PoseStamped', header=stamp, pose=pose),
        'geometry_msgs/msg/PoseStamped')))
    names = [model.names[index] for index in range(2, model.njoints)]
    positions = [float(q[model.joints[index].idx_q]) for index in range(2, model.njoints)]
    state = FACTORY.make('sensor_msgs/msg/JointState', header=stamp, name=names,
                         position=np.array(positions))
    outputs = dict(pipeline.feed('joint_states', bytes(TYPESTORE.serialize_cdr(
        state, 'sensor_msgs/msg/JointState'))))
    return pipeline, outputs


def test_the_bundled_g1_configuration_stands_the_g1_on_its_soles():
    urdf = (robots_directory() / G1_URDF).read_text()
    parameters = read_config(bundled_config('g1.yaml'))
    estimator = parameters['contact_estimator']
    # The G1 in its zero pose, lowered until its soles' collision spheres touch z = 0: with
    # pinocchio alone, not the package's model.
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    ankles = {name: data.oMf[model.getFrameId(estimator[f'contacts.{name}.frame'])]
              for name in estimator['contacts.names']}
    soles = {name: sole_points(urdf, estimator[f'contacts.{name}.frame']) for name in ankles}
    q[2] = -min(float((ankle.rotation @ soles[name].T)[2].min() + ankle.translation[2])
                for name, ankle in ankles.items())
    pin.framesForwardKinematics(model, data, q)
    com_m = pin.centerOfMass(model, data, q)
    corners = []
    for name in ankles:
        prefix = f'contacts.{name}.'
        offset = np.array(estimator[prefix + 'offset_xyz'])
        half = np.array([estimator[prefix + 'half_length'], estimator[prefix + 'half_width']])
        rectangle = offset + np.array([[sx * half[0], sy * half[1], 0.0]
                                       for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
        # The configured rectangle lies on the sole, within what its spheres touch.
        points = soles[name]
        assert np.allclose(rectangle[:, 2], points[:, 2].min())
        hull = ConvexHull(points[:, :2])
        assert (hull.equations @ np.c_[rectangle[:, :2], np.ones(4)].T <= 1e-12).all()
        placement = data.oMf[model.getFrameId(estimator[prefix + 'frame'])]
        corners.extend(placement.act(np.array(corner)) for corner in rectangle)
    corners = np.array(corners)
    assert np.allclose(corners[:, 2], 0.0, atol=1e-12)

    pipeline, outputs = standing(parameters, urdf, model, q)
    contacts = read_contacts(outputs['contacts']).contacts
    assert [contact.name for contact in contacts] == ['contact_0', 'contact_1']
    assert np.allclose([contact.position_m[2] for contact in contacts], 0.0, atol=1e-12)
    # Flat ground, friction 0.7 and 1000 N a foot for 33 kg: the region is the support
    # polygon, the hull of the soles, to within the polygon's precision.
    support = ConvexHull(corners[:, :2])
    polygon = pipeline.region.tracker.polygon
    assert polygon.area_m2 == pytest.approx(support.volume, rel=0.02)
    assert polygon.area_m2 <= support.volume + 1e-12
    expected_margin_m = -float((support.equations @ np.append(com_m[:2], 1.0)).max())
    assert expected_margin_m > 0.05
    assert read_float64(outputs['region/margin'], 'region/margin') == pytest.approx(
        expected_margin_m, abs=parameters['balance_region']['precision'])
    assert read_float64(outputs['chebyshev/com_radius'], 'chebyshev/com_radius') > 0.0


def test_point_feet_on_level_ground_take_the_grounds_normal():
    # The Go2 crouched: each foot's frame turns with its shank, 40 degrees from the vertical,
    # more than the friction pyramid's half-angle. With the ground's normal (go2.yaml) the
    # region is the feet's support polygon; with the frames' axes it is not.
    urdf = (robots_directory() / 'go2_description/urdf/go2.urdf').read_text()
    parameters = read_config(bundled_config('go2.yaml'))
    estimator = parameters['contact_estimator']
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    for index in range(2, model.njoints):
        name = model.names[index]
        q[model.joints[index].idx_q] = 0.8 if 'thigh' in name else -1.5 if 'calf' in name \
            else 0.0
    pin.framesForwardKinematics(model, data, q)
    feet = [data.oMf[model.getFrameId(estimator[f'contacts.{name}.frame'])]
            for name in estimator['contacts.names']]
    q[2] = -feet[0].translation[2]   # the feet's centres at z = 0
    pin.framesForwardKinematics(model, data, q)
    feet = np.array([data.oMf[model.getFrameId(estimator[f'contacts.{name}.frame'])].translation
                     for name in estimator['contacts.names']])
    assert np.allclose(feet[:, 2], 0.0, atol=1e-12)
    tilt = data.oMf[model.getFrameId('FL_foot')].rotation[:, 2]
    assert math.degrees(math.acos(tilt[2])) > 35.0
    com_m = pin.centerOfMass(model, data, q)
    pipeline, outputs = standing(parameters, urdf, model, q)
    contacts = read_contacts(outputs['contacts']).contacts
    assert len(contacts) == 4
    for contact in contacts:
        assert np.allclose(contact.rotation[:, 2], (0.0, 0.0, 1.0), atol=1e-12)
        # x: the foot frame's x, made level (the leg's heading).
        assert contact.rotation[2, 0] == pytest.approx(0.0, abs=1e-12)
    support = ConvexHull(feet[:, :2])
    polygon = pipeline.region.tracker.polygon
    assert polygon.area_m2 == pytest.approx(support.volume, rel=0.02)
    expected_margin_m = -float((support.equations @ np.append(com_m[:2], 1.0)).max())
    assert read_float64(outputs['region/margin'], 'region/margin') == pytest.approx(
        expected_margin_m, abs=parameters['balance_region']['precision'])
    assert read_float64(outputs['chebyshev/com_radius'], 'chebyshev/com_radius') > 0.0
    # The frames' own axes: pyramids tilted 40 degrees, another region (here none at all).
    tilted = {node: {key: value for key, value in values.items()
                     if not key.endswith('.surface_normal')}
              for node, values in parameters.items()}
    tilted_polygon = standing(tilted, urdf, model, q)[0].region.tracker.polygon
    assert tilted_polygon.is_empty or \
        abs(tilted_polygon.area_m2 - support.volume) > 0.1 * support.volume
