# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A test harness around the live nodes.

A private rclpy context, a publisher/recorder node, and bounded spinning (never ``spin()``).

The Talos robot stands on flat ground: the base at the height that puts the soles at z = 0, the
feet loaded through their ankle force-torque sensors.
"""

import contextlib
import time

from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.nodes.contact_estimator_node import BASE_POSE_CLASSES
from balance_monitor.nodes.qos import LATCHED_QOS
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.robot.robots import talos_urdf
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PolygonStamped, PoseArray, WrenchStamped
from helpers import REPOSITORY
from msg_conversions.contacts import contacts_from_cloud
from nav_msgs.msg import Odometry
import numpy as np
import pinocchio as pin
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64, String
from visualization_msgs.msg import MarkerArray

TALOS_CONFIG = REPOSITORY / 'config' / 'talos.yaml'
STANDING_BASE_HEIGHT_M = 1.08305
FOOT_SENSORS = {'left_foot': ('left_ankle_ft', 'leg_left_6_link'),
                'right_foot': ('right_ankle_ft', 'leg_right_6_link')}
HAND_SENSORS = {'left_hand': ('left_wrist_ft', 'wrist_left_ft_link'),
                'right_hand': ('right_wrist_ft', 'wrist_right_ft_link')}
OUTPUTS = {
    'contacts': PointCloud2, 'contacts/frames': PoseArray, 'com': PointStamped,
    'com_target': PointStamped, 'chebyshev/radius': Float64,
    'chebyshev/com_radius': Float64, 'region/polygon': PolygonStamped,
    'region/margin': Float64, 'region/target_margin': Float64,
    'region/commanded_margin': Float64, 'region/markers': MarkerArray,
    '/diagnostics': DiagnosticArray,
}


def talos_parameters(**changes) -> list:
    """Return the talos.yaml parameters (with changes) as rclpy overrides."""
    values = read_parameter_file(TALOS_CONFIG, 'any')
    values.update(changes)
    return [Parameter(name, value=value) for name, value in values.items()]


class Harness:
    """
    Nodes under test plus a harness node that publishes inputs and records outputs.

    :param node_factories: callables ``(context) -> node``.
    :param base_pose_type: ``pose_stamped``, or ``odometry`` (the base pose as a
        nav_msgs/Odometry of ``base_link``).
    """

    def __init__(self, node_factories, base_pose_type: str = 'pose_stamped'):
        """Start the context, the nodes and the recorder."""
        self.context = Context()
        rclpy.init(context=self.context)
        self.nodes = [make(self.context) for make in node_factories]
        self.node = Node('test_harness', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        for node in self.nodes + [self.node]:
            self.executor.add_node(node)
        self.received = {topic: [] for topic in OUTPUTS}
        for topic, message_type in OUTPUTS.items():
            qos = LATCHED_QOS if topic == 'region/polygon' else 50
            self.node.create_subscription(message_type, topic,
                                          lambda message, t=topic: self.received[t].append(
                                              message), qos)
        self.description = self.node.create_publisher(String, 'robot_description', LATCHED_QOS)
        self.joint_states = self.node.create_publisher(JointState, 'joint_states', 10)
        self.base_pose_class = BASE_POSE_CLASSES[base_pose_type]
        self.base_pose = self.node.create_publisher(self.base_pose_class, 'base_pose', 10)
        self.commanded = self.node.create_publisher(PointStamped, 'com_commanded', 10)
        self.wrenches = {name: self.node.create_publisher(WrenchStamped, topic, 10)
                         for name, (topic, _) in {**FOOT_SENSORS, **HAND_SENSORS}.items()}
        self.model = pin.buildModelFromXML(talos_urdf(), pin.JointModelFreeFlyer())
        self.joint_names = [self.model.names[i] for i in range(2, self.model.njoints)]
        self.time_ns = 1_000_000_000

    def close(self) -> None:
        """Destroy the nodes and shut the context down."""
        self.executor.shutdown()
        for node in self.nodes + [self.node]:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def spin_until(self, condition, timeout_s: float = 5.0) -> bool:
        """Spin until ``condition()`` holds or the deadline passes; return whether it held."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return condition()

    def spin_for(self, duration_s: float) -> None:
        """Spin for a fixed time."""
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def stamp(self):
        """Advance the input clock by 10 ms and return the new time, as a message."""
        self.time_ns += 10_000_000
        return rclpy.time.Time(nanoseconds=self.time_ns).to_msg()

    def publish_description(self, urdf: str = None) -> None:
        """Publish robot_description (latched)."""
        self.description.publish(String(data=talos_urdf() if urdf is None else urdf))

    def configuration(self, base_xyz=(0.0, 0.0, STANDING_BASE_HEIGHT_M),
                      base_xyzw=(0.0, 0.0, 0.0, 1.0), joints=None) -> np.ndarray:
        """Build a pinocchio q: base pose, joints neutral unless given by name."""
        q = pin.neutral(self.model)
        q[:3], q[3:7] = base_xyz, base_xyzw
        for name, value in (joints or {}).items():
            q[self.model.joints[self.model.getJointId(name)].idx_q] = value
        return q

    def frame_pose(self, q: np.ndarray, frame: str) -> pin.SE3:
        """Return a frame's world placement for ``q`` (pinocchio, independent of the nodes)."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        return data.oMf[self.model.getFrameId(frame)]

    def publish_state(self, q: np.ndarray, wrench_normals_n: dict, stamp=None,
                      joint_names=None, positions=None, wrench_frames=None) -> None:
        """
        Publish base pose, sensor wrenches and joint state for configuration ``q``.

        :param wrench_normals_n: contact -> normal force [N] along the contact's z axis,
            expressed in its sensor's frame as a real sensor would.
        """
        stamp = stamp or self.stamp()
        message = self.base_pose_class()
        message.header.stamp, message.header.frame_id = stamp, 'world'
        pose = message.pose
        if isinstance(message, Odometry):
            message.child_frame_id, pose = 'base_link', message.pose.pose
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in q[:3])
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
            float(v) for v in q[3:7])
        self.base_pose.publish(message)
        frames = {'left_foot': 'left_sole_link', 'right_foot': 'right_sole_link',
                  'left_hand': 'gripper_left_base_link', 'right_hand': 'gripper_right_base_link'}
        for contact, normal_n in wrench_normals_n.items():
            sensor = (wrench_frames or {}).get(contact, {**FOOT_SENSORS,
                                                         **HAND_SENSORS}[contact][1])
            force_world = self.frame_pose(q, frames[contact]).rotation[:, 2] * normal_n
            force_sensor = self.frame_pose(q, sensor).rotation.T @ force_world \
                if self.model.existFrame(sensor) else force_world
            message = WrenchStamped()
            message.header.stamp, message.header.frame_id = stamp, sensor
            message.wrench.force.x, message.wrench.force.y, message.wrench.force.z = (
                float(v) for v in force_sensor)
            self.wrenches[contact].publish(message)
        state = JointState()
        state.header.stamp = stamp
        state.name = list(joint_names if joint_names is not None else self.joint_names)
        if positions is None:
            positions = [q[self.model.joints[self.model.getJointId(name)].idx_q]
                         if self.model.existJointName(name) else 0.0 for name in state.name]
        state.position = [float(v) for v in positions]
        self.joint_states.publish(state)

    def last(self, topic: str):
        """Return the last message received on a topic (None if none)."""
        messages = self.received[topic]
        return messages[-1] if messages else None

    def margin_of_last_com_m(self) -> float:
        """Return the last com's margin [m] to the polygon of the last contacts, computed here."""
        contacts, _ = contacts_from_cloud(self.last('contacts'))
        mass_kg = sum(inertia.mass for inertia in self.model.inertias)
        com = self.last('com').point
        return signed_distance_m(PolygonComputer().compute(contacts, mass_kg, 9.81),
                                 (com.x, com.y))

    def clear(self) -> None:
        """Forget what was received, but the latched polygon (it is the current state)."""
        for topic, messages in self.received.items():
            if topic != 'region/polygon':
                messages.clear()


@contextlib.contextmanager
def private_node(name: str):
    """Yield a node of a private context and its executor; shut both down after."""
    context = Context()
    rclpy.init(context=context)
    node = Node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def spin_until(executor, condition, timeout_s: float, processes=()) -> bool:
    """Spin until ``condition()``; False at the deadline or when one of ``processes`` ended."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() >= deadline or any(process.poll() is not None
                                               for process in processes):
            return condition()
        executor.spin_once(timeout_sec=0.05)
    return True


def first_margin(process, timeout_s: float = 120.0) -> bool:
    """Wait for a ``region/margin`` from anyone while ``process`` runs; whether one came."""
    with private_node('first_margin_probe') as (node, executor):
        received = []
        node.create_subscription(Float64, 'region/margin', received.append, 10)
        return spin_until(executor, lambda: received, timeout_s, [process])
