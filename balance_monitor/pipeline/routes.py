# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The wiring of the three stages: which stage reads which topic, and what each publishes.

One table, :func:`routes`, says it all; the rest is derived from it: the offline
:class:`~balance_monitor.pipeline.pipeline.Pipeline`'s routes, each node's subscriptions (a
:class:`~balance_monitor.nodes.base.BalanceNode` subscribes the rows of its stage), the topics
``monitor`` hands from node to node in its process (:func:`in_process_topics`) and the
subscriptions a graph of nodes makes (:func:`subscription_counts`). Topic names are relative
(resolved in the node's namespace); message types are ROS type names, so that this layer needs
neither rclpy nor rosbags.
"""

from dataclasses import dataclass
from typing import Any, Callable, Collection, Dict, Mapping, Optional, Sequence, Tuple

from balance_monitor.params.specs import (BASE_POSE_TYPES, contact_candidates,
                                          ESTIMATOR_PARAMETERS, STAGE_NAMES, stage_values)
from balance_monitor.robot.candidates import ContactCandidate, FORCE

ESTIMATOR, SOLVER, REGION = STAGE_NAMES
DESCRIPTION_TYPE = 'std_msgs/msg/String'
POINT_TYPE = 'geometry_msgs/msg/PointStamped'
CLOUD_TYPE = 'sensor_msgs/msg/PointCloud2'
FLOAT_TYPE = 'std_msgs/msg/Float64'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'


@dataclass(frozen=True)
class Route:
    """
    One subscription of one stage.

    :ivar topic: the topic, relative.
    :ivar stage: the stage (and node) that reads it: ``contact_estimator`` ...
    :ivar handler: the name of the stage's method that takes a message (``on_com``).
    :ivar message_type: the ROS type name (``geometry_msgs/msg/PointStamped``).
    :ivar serialized: the handler takes the message's CDR bytes, not a message object.
    :ivar latched: reliable and transient-local (``robot_description``); otherwise the
        sensor-data QoS of the inputs (best effort, volatile).
    :ivar contact: the contact whose force the topic carries, passed to the handler before the
        message ('' for none).
    :ivar unless: a parameter of the stage that, set (true or non-empty), leaves the
        subscription out of the node (``urdf_path``: the model comes from a file); the offline
        pipeline keeps the route, fed only what a recording holds.
    """

    topic: str
    stage: str
    handler: str
    message_type: str
    serialized: bool = True
    latched: bool = False
    contact: str = ''
    unless: str = ''

    def subscribed(self, value_of: Callable[[str], Any]) -> bool:
        """
        Whether the stage's node makes this subscription, with these parameters.

        :param value_of: the stage's parameter lookup (``name -> value``).
        """
        return not (self.unless and value_of(self.unless))


@dataclass(frozen=True)
class Publication:
    """
    One output of one stage.

    :ivar topic: the topic, relative.
    :ivar stage: the stage that publishes it.
    :ivar message_type: the ROS type name.
    :ivar latched: transient-local too, for late joiners; otherwise reliable, depth 1.
    """

    topic: str
    stage: str
    message_type: str
    latched: bool = False


PUBLICATIONS: Tuple[Publication, ...] = (
    Publication('contacts', ESTIMATOR, CLOUD_TYPE),
    Publication('contacts/frames', ESTIMATOR, 'geometry_msgs/msg/PoseArray'),
    Publication('com', ESTIMATOR, POINT_TYPE),
    Publication('com_target', SOLVER, POINT_TYPE),
    Publication('chebyshev/radius', SOLVER, FLOAT_TYPE),
    Publication('chebyshev/com_radius', SOLVER, FLOAT_TYPE),
    Publication('region/polygon', REGION, 'geometry_msgs/msg/PolygonStamped', latched=True),
    Publication('region/margin', REGION, FLOAT_TYPE),
    Publication('region/target_margin', REGION, FLOAT_TYPE),
    Publication('region/commanded_margin', REGION, FLOAT_TYPE),
    Publication('region/markers', REGION, 'visualization_msgs/msg/MarkerArray'),
)


def routes(candidates: Sequence[ContactCandidate],
           base_pose_type: str = 'pose_stamped') -> Tuple[Route, ...]:
    """
    Return every subscription of the three stages, by topic in the pipeline's order.

    Within a topic the stages come in pipeline order (estimator, solver, region): the order in
    which the offline pipeline and ``monitor``'s local bus deliver a message to them.

    :param candidates: the estimator's candidate contacts: each force-activated one adds its
        ``wrench_topic``.
    :param base_pose_type: ``pose_stamped`` or ``odometry``: the type of ``base_pose``.
    """
    table = [
        Route('robot_description', ESTIMATOR, 'on_robot_description', DESCRIPTION_TYPE,
              serialized=False, latched=True, unless='urdf_path'),
        # The solver's and the region's: the URDF's mass counts while their mass is 0.
        Route('robot_description', SOLVER, 'on_robot_description', DESCRIPTION_TYPE,
              serialized=False, latched=True),
        Route('robot_description', REGION, 'on_robot_description', DESCRIPTION_TYPE,
              serialized=False, latched=True),
        Route('joint_states', ESTIMATOR, 'on_joint_state', 'sensor_msgs/msg/JointState'),
        Route('base_pose', ESTIMATOR, 'on_base_pose', BASE_POSE_TYPES[base_pose_type],
              unless='fixed_base'),
        Route('contacts', SOLVER, 'on_contacts', CLOUD_TYPE),
        Route('contacts', REGION, 'on_contacts', CLOUD_TYPE),
        Route('com', SOLVER, 'on_com', POINT_TYPE),
        Route('com', REGION, 'on_com', POINT_TYPE),
        Route('com_target', REGION, 'on_target', POINT_TYPE),
        Route('chebyshev/com_radius', REGION, 'on_com_radius', FLOAT_TYPE),
        Route('com_commanded', REGION, 'on_commanded', POINT_TYPE, serialized=False),
    ]
    table += [Route(candidate.wrench_topic, ESTIMATOR, 'on_wrench', WRENCH_TYPE,
                    contact=candidate.name)
              for candidate in candidates if candidate.activation == FORCE]
    return tuple(table)


def configured_routes(parameters: Mapping[str, Mapping[str, Any]]) -> Tuple[Route, ...]:
    """
    Return :func:`routes` for each node's parameters, as a parameter file gives them.

    :param parameters: by node name, ``name -> value`` (unset: the default).
    :raises ConfigError: an invalid estimator parameter.
    """
    lookup = parameters[ESTIMATOR].__getitem__
    return routes(contact_candidates(lookup),
                  stage_values(ESTIMATOR_PARAMETERS, lookup)['base_pose_type'])


def in_process_topics(stages: Collection[str] = STAGE_NAMES,
                      table: Optional[Sequence[Route]] = None) -> Tuple[str, ...]:
    """
    Return the topics that one stage of ``stages`` publishes and another reads.

    In ``monitor`` these go from node to node in the process (its local bus), not over DDS:
    they have no subscription in the graph. A stage left out of the process leaves its outputs
    to a publisher elsewhere, which the others then subscribe to over DDS.

    :param table: the routes; None: those without wrench topics (no stage publishes one).
    """
    produced = {publication.topic for publication in PUBLICATIONS if publication.stage in stages}
    return tuple(dict.fromkeys(route.topic for route in (routes(()) if table is None else table)
                               if route.stage in stages and route.topic in produced))


def subscription_counts(parameters: Mapping[str, Mapping[str, Any]],
                        stages: Collection[str] = STAGE_NAMES,
                        one_process: bool = False) -> Dict[str, int]:
    """
    Return, by relative topic, how many subscriptions the nodes of ``stages`` make in the graph.

    :param parameters: each node's parameters by node name, as :func:`configured_routes`.
    :param one_process: the nodes run in one process (``monitor``): the topics between them
        (:func:`in_process_topics`) have none.
    """
    table = configured_routes(parameters)
    local = in_process_topics(stages, table) if one_process else ()
    counts: Dict[str, int] = {}
    for route in table:
        if route.stage in stages and route.topic not in local and \
                route.subscribed(parameters[route.stage].get):
            counts[route.topic] = counts.get(route.topic, 0) + 1
    return counts
