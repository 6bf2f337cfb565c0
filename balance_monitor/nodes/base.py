# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
What the three nodes share: parameters from specs, validated updates, health on /diagnostics.

Parameters are declared from :mod:`balance_monitor.params.specs` specs, with descriptors that carry
the unit and the range. An update is checked by the same functions that check start-up values,
plus the node's own :meth:`BalanceNode.check_parameters`; an invalid update is rejected with
its reason and changes nothing. Health is published at 1 Hz (with ``handler_timing``, with
the CPU time of each input's handler); an input older than ``input_timeout_s`` makes the node
STALE. An input that cannot be used is dropped and counted; one whose handling raises an
unexpected error (a defect) is dropped too, logged with its traceback and reported as an
ERROR, and the node goes on with the next.
"""

import argparse
import contextlib
import faulthandler
import functools
import re
import sys
import time
import traceback
from typing import Any, Callable, Dict, Iterable, List, NamedTuple, Optional, Sequence, Tuple

from balance_monitor.core.errors import BalanceMonitorError, InputError
from balance_monitor.nodes.local_bus import LocalBus
from balance_monitor.nodes.qos import LATCHED_QOS, OUTPUT_QOS, sensor_data_qos
from balance_monitor.nodes.stop_signals import stop_requests
from balance_monitor.params.parameter_file import (declared_by_rclpy, no_such_parameter,
                                                   ParameterFile)
from balance_monitor.params.specs import check_value, ConfigError, declared_spec, ParameterSpec
from balance_monitor.pipeline.health import DroppedInputs, ERROR, Health, STALE
from balance_monitor.pipeline.routes import PUBLICATIONS, Route
from balance_monitor.pipeline.stage import Stage
from diagnostic_msgs.msg import DiagnosticArray
from msg_conversions.common import Stamp
from msg_conversions.diagnostics import diagnostic_array, handler_cpu_values
from msg_conversions.factory import RclpyFactory
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
import rclpy
from rclpy.context import Context
from rclpy.event_handler import (PublisherEventCallbacks, QoSPublisherMatchedInfo,
                                 QoSRequestedIncompatibleQoSInfo, SubscriptionEventCallbacks)
from rclpy.exceptions import (InvalidParameterTypeException, NameValidationException,
                              ParameterException, ParameterUninitializedException)
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSPolicyKind, QoSProfile
from rclpy.signals import SignalHandlerOptions

_TYPES = {
    'bool': ParameterType.PARAMETER_BOOL,
    'int': ParameterType.PARAMETER_INTEGER,
    'double': ParameterType.PARAMETER_DOUBLE,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
}
_UNSET = {'string_array': Parameter.Type.STRING_ARRAY}
# Configuration errors (bad parameters, unreadable URDF): the node cannot start.
STARTUP_ERRORS = (ValueError, ParameterException)
RCLError = _rclpy.RCLError   # as rclpy's own modules name it
DIAGNOSTICS_PERIOD_S = 1.0
SPIN_TIMEOUT_S = 0.5
WARNING_THROTTLE_S = 2.0
SHUTDOWN_TIMEOUT_S = 5.0


def descriptor(spec: ParameterSpec, contact: str = '') -> ParameterDescriptor:
    """Return the ROS descriptor of a parameter: type, description with unit, range."""
    unit = f' [{spec.unit}]' if spec.unit else ''
    result = ParameterDescriptor(name=spec.full_name(contact), type=_TYPES[spec.kind],
                                 description=spec.description + unit,
                                 read_only=spec.read_only)
    if spec.kind == 'double' and spec.minimum is not None:
        result.floating_point_range = [FloatingPointRange(
            from_value=float(spec.minimum), to_value=float(spec.maximum), step=0.0)]
    elif spec.kind == 'int' and spec.minimum is not None:
        result.integer_range = [IntegerRange(from_value=int(spec.minimum),
                                             to_value=int(spec.maximum), step=1)]
    return result


def _type_reason(name: str, spec: ParameterSpec, text: str) -> str:
    """Return rclpy's text of a value of the wrong type, with the usual slip's remedy."""
    text = text.removesuffix(f': {name}')   # rclpy appends the name it gave already
    if spec.kind in ('double', 'double_array') and "of type 'INTEGER" in text:
        return text + ' (ROS 2 converts no type: write doubles with a decimal point, 30.0 for 30)'
    if spec.kind == 'int' and "of type 'DOUBLE'" in text:
        return text + ' (ROS 2 converts no type: write integers without a decimal point)'
    return text


class BalanceNode(Node):
    """
    A balance_monitor node: a :class:`~balance_monitor.pipeline.stage.Stage` behind DDS.

    :param node_name: default node name.
    :param bus: in-process delivery to the other nodes of ``monitor`` (None: DDS only).
    :param kwargs: passed to :class:`rclpy.node.Node` (``parameter_overrides``, ``context``).
    """

    def __init__(self, node_name: str, bus: Optional[LocalBus] = None, **kwargs):
        """Create the health publisher and its timer."""
        super().__init__(node_name, **kwargs)
        self.stage_name = node_name   # get_name() is what a remapping makes of it
        self.bus = bus
        self.factory = RclpyFactory()
        self.stage: Optional[Stage] = None
        self.routes: List[Route] = []   # the rows of the routes table this node subscribes
        self._specs: Dict[str, tuple] = {}
        self._outputs: Dict[str, Any] = {}
        # Subscriptions matched to each output, kept by the publishers' matched events: asking
        # rmw (get_subscription_count) cost ~5 µs a call, nine calls a frame.
        self._matched: Dict[str, int] = {}
        self._last_input_s: Optional[float] = None
        # Latched inputs a publisher offers with QoS they cannot take: topic -> what to do.
        self._incompatible_qos: Dict[str, str] = {}
        self.dropped = DroppedInputs()
        # While handler_timing: topic -> [messages, thread CPU ns in its handler] this period.
        self._handler_cpu_ns: Optional[Dict[str, List[int]]] = None
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self.publish_health)

    @property
    def health(self) -> Health:
        """Return the stage's health."""
        return self.stage.health

    def declare_specs(self, specs: Sequence[ParameterSpec], contact: str = '') -> None:
        """Declare parameters from specs (validated by :func:`config.check_value` too)."""
        for spec in specs:
            name = spec.full_name(contact)
            default = _UNSET.get(spec.kind, spec.default) if spec.default == [] else \
                spec.default
            try:
                self.declare_parameter(name, default, descriptor(spec, contact))
            except InvalidParameterTypeException as error:
                raise ValueError(_type_reason(name, spec, str(error))) from None
            self._specs[name] = (spec, contact)

    def lookup(self, overrides: Optional[Dict[str, Any]] = None) -> Callable[[str], Any]:
        """Return a parameter lookup: ``overrides`` first, then the current values."""
        pending = overrides or {}

        def value_of(name: str):
            if name in pending:
                return pending[name]
            if not self.has_parameter(name):
                raise KeyError(name)
            try:
                value = self.get_parameter(name).value
            except ParameterUninitializedException:
                raise KeyError(name) from None
            if value is None:
                raise KeyError(name)
            return list(value) if isinstance(value, (list, tuple)) or hasattr(
                value, 'tolist') else value
        return value_of

    def value(self, name: str):
        """Return a parameter's current value."""
        return self.get_parameter(name).value

    def advertise(self, outputs: Dict[str, tuple]) -> None:
        """
        Create the publishers of the stage's outputs: ``topic -> (type, qos)``.

        The stage then asks them whether a display-only output is subscribed before building it.
        """
        for topic, (message_type, qos) in outputs.items():
            publisher = self.create_publisher(
                message_type, topic, qos, event_callbacks=PublisherEventCallbacks(
                    matched=functools.partial(self._on_matched, topic)))
            self._matched[topic] = publisher.get_subscription_count()
            # Volatile topics are published only while someone subscribes (a late subscriber
            # would miss those messages anyway); latched ones always, for late joiners.
            lazy = publisher.qos_profile.durability == DurabilityPolicy.VOLATILE
            self._outputs[topic] = (publisher, publisher.topic_name, lazy)
            if self.bus is not None:
                self.bus.produces(publisher.topic_name)
        self.stage.wanted = self._subscribed

    def _on_matched(self, topic: str, info: QoSPublisherMatchedInfo) -> None:
        self._matched[topic] = info.current_count

    def _subscribed(self, topic: str) -> bool:
        """Whether anything, here or over DDS, subscribes to one of the stage's outputs."""
        return self._matched[topic] > 0 or (
            self.bus is not None and self.bus.has_subscribers(self._outputs[topic][1]))

    def input_qos(self) -> QoSProfile:
        """Return the QoS of the inputs but robot_description: sensor data's, as deep as set."""
        return sensor_data_qos(self.value('input_queue_depth'))

    def subscribe(self, message_type, topic: str, handler, *args,
                  qos: Optional[QoSProfile] = None, serialized: bool = False) -> None:
        """
        Feed a topic's messages to a stage handler (``handler(*args, message)``).

        :param qos: the subscription's QoS; None: :meth:`input_qos`.
        :param serialized: the handler takes the message's CDR bytes (a sensor input, or a
            per-frame topic of the stages: taken from DDS without building a Python message).
        """
        def deliver(message):
            self.feed(handler, *args, message, topic=topic)

        def deliver_latched(message):
            self._incompatible_qos.pop(topic, None)   # a publisher's QoS fits: its message came
            deliver(message)
        qos = self.input_qos() if qos is None else qos
        resolved = self.resolve_topic_name(topic)
        if self.bus is not None and self.bus.carries(resolved):
            self.bus.subscribe(resolved, deliver)
        elif qos.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            # A volatile or best-effort publisher cannot serve a transient-local subscription:
            # nothing would ever come, and the stage could only say that it waits.
            self.create_subscription(message_type, topic, deliver_latched, qos, raw=serialized,
                                     event_callbacks=SubscriptionEventCallbacks(
                                         incompatible_qos=functools.partial(
                                             self._on_incompatible_qos, topic)))
        else:
            self.create_subscription(message_type, topic, deliver, qos, raw=serialized)

    def _on_incompatible_qos(self, topic: str, info: QoSRequestedIncompatibleQoSInfo) -> None:
        policy = QoSPolicyKind(int(info.last_policy_kind)).name
        self._incompatible_qos[topic] = (
            f'a publisher of {topic} offers incompatible QoS ({policy}), so nothing comes from '
            'it: publish it reliable and transient-local, as robot_state_publisher does')
        self.get_logger().warning(self._incompatible_qos[topic])

    def feed(self, handler, *args, topic: str = '') -> None:
        """
        Run a stage handler: publish its outputs, or drop the input and report why.

        An output is a message object or, for the per-frame topics, its CDR bytes: rclpy
        publishes either, and the local bus hands it on as it is.

        :param topic: the input's topic, named when its handling fails.
        """
        timing = self._handler_cpu_ns
        start_ns = 0 if timing is None else time.thread_time_ns()
        try:
            outputs = handler(*args)
        except InputError as error:
            self.get_logger().warning(f'rejected input: {error}',
                                      throttle_duration_sec=WARNING_THROTTLE_S)
            self.stage.reject(error)
            self.dropped.reject(str(error))
            return
        except Exception as error:   # a defect: this input is lost, not the node
            self.get_logger().error(f'internal error on {topic or "an input"}, input dropped:\n'
                                    f'{traceback.format_exc()}',
                                    throttle_duration_sec=WARNING_THROTTLE_S)
            self.dropped.fail(f'{topic or "an input"}: {type(error).__name__}: {error}')
            return
        if timing is not None:   # the stage's work alone: what it publishes is not counted
            spent = timing.setdefault(topic, [0, 0])
            spent[0] += 1
            spent[1] += time.thread_time_ns() - start_ns
        self._last_input_s = time.monotonic()
        if topic in self.stage.rejected_latched:   # not raised: the stage keeps what it had
            self.dropped.reject(f'{topic}: {self.stage.rejected_latched[topic]}')
        for output_topic, message in outputs:
            publisher, resolved, lazy = self._outputs[output_topic]
            if not lazy or self._matched[output_topic] > 0:
                publisher.publish(message)
            if self.bus is not None:
                self.bus.publish(resolved, message)
        for event in self.stage.drain_events():
            self.get_logger().info(event)
        if self.stage.health.level == ERROR:
            self.get_logger().error(self.stage.health.message,
                                    throttle_duration_sec=WARNING_THROTTLE_S)

    def advertise_outputs(self) -> None:
        """Create the publishers of the stage's rows of :data:`routes.PUBLICATIONS`."""
        self.advertise({publication.topic: (self.factory.message_class(publication.message_type),
                                            LATCHED_QOS if publication.latched else OUTPUT_QOS)
                        for publication in PUBLICATIONS if publication.stage == self.stage_name})

    def subscribe_routes(self, table: Sequence[Route]) -> None:
        """
        Subscribe the stage's rows of the routes table (:mod:`balance_monitor.pipeline.routes`).

        A row whose ``unless`` parameter is set is left out (``robot_description`` with a
        ``urdf_path``); the rows subscribed are kept in :attr:`routes`.
        """
        for route in table:
            if route.stage != self.stage_name or not route.subscribed(self.value):
                continue
            handler = getattr(self.stage, route.handler)
            self.subscribe(self.factory.message_class(route.message_type), route.topic, handler,
                           *((route.contact,) if route.contact else ()),
                           qos=LATCHED_QOS if route.latched else None,
                           serialized=route.serialized)
            self.routes.append(route)

    def watch_parameters(self) -> None:
        """Start validating and applying updates (call once every parameter is declared)."""
        self._time_handlers()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)

    def check_parameters(self, lookup: Callable[[str], Any]) -> None:
        """Build the node's configuration from ``lookup``; raise ConfigError if invalid."""

    def apply_parameters(self) -> None:
        """Rebuild what depends on parameters after an accepted update."""

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        proposed = {}
        try:
            for parameter in parameters:
                known = self._specs.get(parameter.name)
                if known is None:
                    continue
                proposed[parameter.name] = check_value(known[0], parameter.value, known[1])
            if proposed:
                self.check_parameters(self.lookup(proposed))
        except ConfigError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters) -> None:
        if any(parameter.name in self._specs for parameter in parameters):
            self._time_handlers()
            self.apply_parameters()

    def _time_handlers(self) -> None:
        """Start or stop timing the stage's handlers, as ``handler_timing`` says."""
        if self.value('handler_timing') != (self._handler_cpu_ns is not None):
            self._handler_cpu_ns = {} if self.value('handler_timing') else None

    def publish_health(self) -> None:
        """
        Publish the node's DiagnosticArray (STALE when inputs stopped), with what it dropped.

        While ``handler_timing`` is on, the values add ``handler_cpu_us.<topic>``: the mean CPU
        time of this thread in the handler of each input that came since the last report.

        The status is named by the node's name with its namespace (``robot1/balance_region``;
        ``balance_region`` at the root), so that two robots' nodes can be told apart. A STALE
        node waiting for a latched input that a publisher offers with QoS it cannot take (a
        volatile robot_description) says so, and what to change.
        """
        timeout = self.value('input_timeout_s')
        health = self.stage.health
        if self._last_input_s is not None and health.level != STALE and \
                time.monotonic() - self._last_input_s > timeout:
            health.update(STALE, f'no input for more than {timeout:g} s')
        report = self.dropped.report(health, self.stage.rejected_latched)
        if self._handler_cpu_ns:
            report.values.update(handler_cpu_values(self._handler_cpu_ns))
            self._handler_cpu_ns = {}
        if self._incompatible_qos and report.level == STALE:   # the reason it waits, likely
            report.message = '; '.join([report.message, *self._incompatible_qos.values()])
        now = self.get_clock().now().seconds_nanoseconds()
        self._diagnostics.publish(diagnostic_array(
            self.factory, Stamp(*now), self.get_fully_qualified_name().lstrip('/'),
            self.get_namespace(), report))


@contextlib.contextmanager
def shutdown_watchdog(timeout_s: float = SHUTDOWN_TIMEOUT_S):
    """
    End the process (status 1, every thread's traceback on stderr) if tearing down hangs.

    Seen once in about 40 test runs: a node given SIGINT while its peers were leaving spun at
    100 % CPU for an hour inside Fast DDS's participant destruction, waiting for a discovery
    callback. faulthandler's watchdog is a C thread that needs no GIL, so it fires even while
    such a call holds it.

    :param timeout_s: how long the teardown may take [s].
    """
    faulthandler.dump_traceback_later(timeout_s, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def rcl_reason(error: Exception) -> str:
    """
    Return an rcl error in one line, without rcl's source locations.

    ``failed to initialize rcl: Couldn't parse params file: '--params-file x.yaml'. Error: Error
    opening YAML file, at /project/src/parser.c:271, at ...`` is ``Couldn't parse params file:
    '--params-file x.yaml'. Error: Error opening YAML file``.
    """
    text = ' '.join(str(error).split())
    text = re.sub(r'(, at /\S+:\d+)+', '', text)
    return text.removeprefix('failed to initialize rcl: ').strip()


class RosArgumentsError(BalanceMonitorError, ValueError):
    """ROS arguments that rcl, or a node, cannot take; the message is one line."""


def init_own_context(context: Context, args: Sequence[str]) -> None:
    """
    Initialise a tool's own context with its command line, leaving SIGINT and SIGTERM to it.

    :param args: the command line rclpy takes (``--ros-args ...``, a program name first or not).
    :raises RosArgumentsError: an unknown ROS argument, a malformed remapping or parameter, an
        unreadable parameter file.
    """
    try:
        rclpy.init(args=list(args), context=context,
                   signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.UnknownROSArgsError as error:
        raise RosArgumentsError(f'unknown ROS arguments: {error}') from None
    except RCLError as error:
        raise RosArgumentsError(f'--ros-args: {rcl_reason(error)}') from None


def own_node(name: str, context: Context) -> Node:
    """
    Return a tool's node in its own context.

    :raises RosArgumentsError: a parameter or name of the ROS arguments the node cannot take
        (``use_sim_time:=maybe``).
    """
    try:
        return Node(name, context=context)
    except (ParameterException, NameValidationException, RCLError) as error:
        raise RosArgumentsError(f'--ros-args: {error}') from None


class RosArguments(NamedTuple):
    """
    The parameters a command line gives in its ``--ros-args`` sections.

    :ivar params_files: the ``--params-file`` paths.
    :ivar overrides: each ``-p [node:]name:=value``, as (node name or '', parameter name).
    """

    params_files: List[str]
    overrides: List[Tuple[str, str]]


# rcl's ROS arguments that take a value (the next token).
_VALUED_ROS_FLAGS = ('-r', '--remap', '-p', '--param', '--params-file', '--log-level', '-e',
                     '--enclave', '--log-config-file', '--log-file-name')


def split_ros_arguments(args: Sequence[str]) -> Tuple[List[str], List[Tuple[str, str]]]:
    """
    Split a command line into the program's own arguments and its ROS arguments.

    Read without rcl, which would raise on what it cannot take (a params file that does not
    exist): ``rclpy.init`` says that later, as a start-up error.

    :return: ``(own, flags)``: the arguments outside the ``--ros-args`` sections (each ends
        at ``--`` or the end), and each ROS argument inside as ``(flag, value)``, value ''
        for a flag without one (``--enable-rosout-logs``).
    """
    own, flags, ros_args = [], [], False
    tokens = iter(args)
    for token in tokens:
        if token == '--ros-args':
            ros_args = True
        elif ros_args and token == '--':
            ros_args = False
        elif not ros_args:
            own.append(token)
        else:
            flags.append((token, next(tokens, '') if token in _VALUED_ROS_FLAGS else ''))
    return own, flags


def ros_arguments(args: Sequence[str]) -> RosArguments:
    """Return the parameters of a command line's ``--ros-args`` sections."""
    _, flags = split_ros_arguments(args)
    overrides = [value.partition(':=')[0].rpartition(':')[::2] for flag, value in flags
                 if flag in ('-p', '--param')]
    return RosArguments([value for flag, value in flags if flag == '--params-file' and value],
                        [(target, name) for target, name in overrides if name])


def warn_of_parameters(nodes: Sequence[BalanceNode], args: Sequence[str]) -> None:
    """
    Log what in the command line's parameters looks wrong, which the nodes still start with.

    A misspelt parameter (``frition``) is dropped by rclpy without a word, and leaves its
    default in place: in a parameter file (see
    :meth:`~balance_monitor.params.parameter_file.ParameterFile.warnings`) or a ``-p`` override.
    """
    logger = nodes[0].get_logger()
    arguments = ros_arguments(args)
    for path in arguments.params_files:
        try:
            warnings = ParameterFile(path).warnings(nodes[0].get_namespace())
        except ConfigError:   # what rcl read, this reader cannot: rcl's reading stands
            continue
        for warning in warnings:
            logger.warning(f'{path}: {warning}')
    for target, name in arguments.overrides:
        given = [node.stage_name for node in nodes if target in ('', node.get_name())]
        if given and not declared_by_rclpy(name) and not any(declared_spec(stage, name)
                                                             for stage in given):
            logger.warning(f'-p {name}: {no_such_parameter(given, name)}: ignored')


ROS_ARGS_HELP = ('ROS arguments follow --ros-args: --params-file FILE, -p [NODE:]NAME:=VALUE, '
                 '-r FROM:=TO, -r __ns:=/NAMESPACE, -p use_sim_time:=true ...')


def command_line(prog: str, doc: str, args: Optional[Sequence[str]] = None,
                 configure: Optional[Callable[[argparse.ArgumentParser], None]] = None,
                 epilog: str = '') -> argparse.Namespace:
    """
    Read an executable's own options (those outside ``--ros-args``); ``--help`` exits 0.

    Runs before ``rclpy.init``: ``--help`` or an unknown option (exit 2, with the usage)
    ends the process before any node exists.

    :param prog: the executable's name.
    :param doc: its module docstring: the first line is the description.
    :param args: the command line without the program (None: ``sys.argv[1:]``).
    :param configure: adds the executable's options to the parser.
    :param epilog: said after the options, before the ROS arguments.
    """
    parser = argparse.ArgumentParser(prog=prog, usage='%(prog)s [options] [--ros-args ...]',
                                     description=doc.strip().splitlines()[0],
                                     epilog=' '.join(filter(None, (epilog, ROS_ARGS_HELP))))
    if configure is not None:
        configure(parser)
    return parser.parse_args(split_ros_arguments(sys.argv[1:] if args is None else args)[0])


def run(make_nodes: Callable[[], Iterable[Node]], name: str, args=None) -> int:
    """
    Spin nodes on one EventsExecutor until Ctrl-C or shutdown (the Jazzy entry-point pattern).

    SIGINT and SIGTERM end the spin between callbacks (see
    :func:`~balance_monitor.nodes.stop_signals.stop_requests`), within ``SPIN_TIMEOUT_S``.

    :param make_nodes: yields the nodes, built after ``rclpy.init``.
    :param name: the executable's name, for the start-up error.
    :param args: command-line arguments for rclpy (``--ros-args ...``).
    :return: 0, or 2 after a one-line message when a node cannot start.
    """
    with stop_requests() as stop_requested:
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except RCLError as error:   # --ros-args rcl cannot take: a params file, a remapping
            print(f'{name}: cannot start: {rcl_reason(error)}', file=sys.stderr)
            return 2
        nodes = []
        executor = EventsExecutor()
        try:
            for node in make_nodes():
                nodes.append(node)
                executor.add_node(node)
            if nodes:
                warn_of_parameters(nodes, sys.argv if args is None else args)
            while rclpy.ok() and not stop_requested():
                executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        except STARTUP_ERRORS as error:
            print(f'{name}: cannot start: {error}', file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            with shutdown_watchdog():
                executor.shutdown()
                for node in nodes:
                    node.destroy_node()
                rclpy.try_shutdown()
    return 0
