# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The routes table: the pipeline's routes, and the subscriptions the live nodes make."""

from balance_monitor.nodes.local_bus import LocalBus
from balance_monitor.nodes.monitor import NODE_CLASSES
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import STAGE_NAMES
from balance_monitor.params.topic_names import OUTPUT_TOPICS
from balance_monitor.pipeline.estimator_stage import EstimatorStage
from balance_monitor.pipeline.pipeline import Pipeline
from balance_monitor.pipeline.routes import (configured_routes, in_process_topics, PUBLICATIONS,
                                             subscription_counts)
from balance_monitor.robot.robots import talos_urdf
from msg_conversions.factory import RclpyFactory
import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from ros_harness import Harness, TALOS_CONFIG, talos_parameters

ESTIMATOR, SOLVER, REGION = STAGE_NAMES
WRENCHES = ('left_ankle_ft', 'right_ankle_ft', 'left_wrist_ft', 'right_wrist_ft')
# talos.yaml's wiring, written out as the README's topic tables give it.
TALOS_ROUTES = {
    'robot_description': [ESTIMATOR, SOLVER, REGION], 'joint_states': [ESTIMATOR],
    'base_pose': [ESTIMATOR], 'contacts': [SOLVER, REGION], 'com': [SOLVER, REGION],
    'com_target': [REGION], 'chebyshev/com_radius': [REGION], 'com_commanded': [REGION],
    **{topic: [ESTIMATOR] for topic in WRENCHES},
}


def test_the_pipelines_routes_are_the_tables():
    pipeline = Pipeline(RclpyFactory(), read_config(TALOS_CONFIG))
    table = configured_routes(read_config(TALOS_CONFIG))
    assert {topic: [stage for stage, _ in handlers]
            for topic, handlers in pipeline.routes.items()} == TALOS_ROUTES
    by_topic = {}
    for route in table:
        by_topic.setdefault(route.topic, []).append(route.stage)
    assert by_topic == TALOS_ROUTES
    assert list(pipeline.routes) == list(by_topic)   # the table's order, the replay's
    assert pipeline.serialized_topics == {'joint_states', 'base_pose', *WRENCHES}


def test_the_publications_are_the_interfaces_outputs():
    # The topic-name rules (params) cannot import the table (pipeline): both list the outputs.
    assert tuple(publication.topic for publication in PUBLICATIONS) == OUTPUT_TOPICS


def test_each_wrench_route_feeds_its_contacts_force(monkeypatch):
    fed = []
    monkeypatch.setattr(EstimatorStage, 'on_wrench',
                        lambda stage, contact, data: fed.append((contact, data)) or [])
    pipeline = Pipeline(RclpyFactory(), read_config(TALOS_CONFIG))
    for topic in WRENCHES:
        assert pipeline.feed(topic, topic.encode()) == []
    assert fed == [('left_foot', b'left_ankle_ft'), ('right_foot', b'right_ankle_ft'),
                   ('left_hand', b'left_wrist_ft'), ('right_hand', b'right_wrist_ft')]


def test_the_conditions_leave_the_estimators_subscriptions_out():
    parameters = read_config(TALOS_CONFIG)
    assert subscription_counts(parameters)['robot_description'] == 3
    parameters[ESTIMATOR].update(urdf_path='/robot.urdf', fixed_base=True)
    counts = subscription_counts(parameters)
    assert counts['robot_description'] == 2 and 'base_pose' not in counts


def test_in_one_process_the_stages_outputs_they_read_go_between_them():
    assert in_process_topics() == ('contacts', 'com', 'com_target', 'chebyshev/com_radius')
    assert in_process_topics((SOLVER, REGION)) == ('com_target', 'chebyshev/com_radius')
    assert in_process_topics((ESTIMATOR, REGION)) == ('contacts', 'com')
    assert in_process_topics((REGION,)) == ()


def graph_subscriptions(live: Harness, node) -> dict:
    """Return a node's subscriptions in the graph: full topic -> (type, QoS)."""
    found = {}
    for topic, _ in live.node.get_subscriber_names_and_types_by_node(
            node.get_name(), node.get_namespace()):
        for info in live.node.get_subscriptions_info_by_topic(topic):
            if info.node_name == node.get_name():
                found[topic] = (info.topic_type, info.qos_profile)
    return found


def table_subscriptions(table, stage: str, overrides: dict, local=()) -> dict:
    """Return a stage's rows of the table its node subscribes: full topic -> (type, latched)."""
    return {'/' + route.topic: (route.message_type, route.latched) for route in table
            if route.stage == stage and route.topic not in local
            and route.subscribed(lambda name: overrides.get(name))}


def assert_graph_is_table(live: Harness, node, expected: dict) -> None:
    """Check a node's subscriptions in the graph: the topics, types and QoS of ``expected``."""
    assert live.spin_until(lambda: set(graph_subscriptions(live, node)) == set(expected),
                           timeout_s=20.0), (graph_subscriptions(live, node), expected)
    for topic, (message_type, qos) in graph_subscriptions(live, node).items():
        expected_type, latched = expected[topic]
        assert message_type == expected_type, topic
        if latched:
            assert (qos.reliability, qos.durability) == (
                ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL), topic
        else:
            assert (qos.reliability, qos.durability) == (
                ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE), topic


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('changes', [{}, {'fixed_base': True, 'base_pose_type': 'odometry'},
                                     {'base_pose_type': 'odometry'}, {'urdf_path': True}])
def test_the_subscriptions_each_node_makes_are_its_rows_of_the_table(changes, tmp_path):
    if changes.get('urdf_path'):
        urdf = tmp_path / 'talos.urdf'
        urdf.write_text(talos_urdf())
        changes = {'urdf_path': str(urdf)}
    overrides = talos_parameters(**changes)
    values = {parameter.name: parameter.value for parameter in overrides}
    table = configured_routes({ESTIMATOR: values})
    live = Harness([lambda context, cls=cls: cls(context=context, parameter_overrides=overrides)
                    for cls in NODE_CLASSES], changes.get('base_pose_type', 'pose_stamped'))
    try:
        for node, stage in zip(live.nodes, STAGE_NAMES):
            assert node.routes == [route for route in table if route.stage == stage
                                   and route.subscribed(values.get)]
            assert_graph_is_table(live, node, table_subscriptions(table, stage, values))
        types = {'/' + publication.topic: publication.message_type
                 for publication in PUBLICATIONS}
        for node, stage in zip(live.nodes, STAGE_NAMES):
            published = dict(live.node.get_publisher_names_and_types_by_node(
                node.get_name(), node.get_namespace()))
            assert {topic: kinds[0] for topic, kinds in published.items()
                    if topic != '/diagnostics' and not topic.startswith('/rosout')
                    and not topic.startswith('/parameter_events')} == {
                '/' + publication.topic: types['/' + publication.topic]
                for publication in PUBLICATIONS if publication.stage == stage}
    finally:
        live.close()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('without', [(), (ESTIMATOR,), (SOLVER,)])
def test_in_one_process_the_topics_between_the_nodes_go_by_the_bus_only(without):
    bus = LocalBus()
    overrides = talos_parameters()
    values = {parameter.name: parameter.value for parameter in overrides}
    running = [stage for stage in STAGE_NAMES if stage not in without]
    live = Harness([lambda context, cls=cls: cls(context=context, bus=bus,
                                                 parameter_overrides=overrides)
                    for cls, stage in zip(NODE_CLASSES, STAGE_NAMES) if stage in running])
    try:
        local = in_process_topics(running)
        carried = {'/' + route.topic for route in configured_routes({ESTIMATOR: values})
                   if bus.has_subscribers('/' + route.topic)}
        assert carried == {'/' + topic for topic in local}
        table = configured_routes({ESTIMATOR: values})
        for node, stage in zip(live.nodes, running):
            assert_graph_is_table(live, node, table_subscriptions(table, stage, values, local))
    finally:
        live.close()
