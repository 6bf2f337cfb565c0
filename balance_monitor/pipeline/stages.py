# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The three stages of the pipeline, message in, messages out, without ROS.

Each stage is what one node does: it reads input messages, calls the core and returns the
messages to publish as ``(topic, message)`` pairs. The nodes publish them over DDS; the replay
writes them to a bag. What passes every frame is serialized, as DDS and bags carry it: the
estimator's sensor inputs (joint states, base pose, wrenches; see
:mod:`msg_conversions.sensor_inputs`) and the stages' own per-frame topics (``contacts``,
``com``, ``com_target``, the radii and margins; see :mod:`msg_conversions.serialized`), built
and read as CDR bytes. ``robot_description`` and ``com_commanded`` come as message objects
(rclpy or rosbags); the display outputs ``contacts/frames`` and ``region/markers`` are built
as CDR bytes too, and the polygon (rare) with a message factory. An unusable input raises
:class:`~balance_monitor.core.errors.InputError` (the caller drops it and reports it); the
stage's :class:`~msg_conversions.diagnostics.Health` says how it is doing, and ``events``
collects what is worth logging (contact switches, a model loaded).
"""

from typing import Callable, Dict, List, Optional, Sequence, Tuple

from balance_monitor.core.chebyshev import ChebyshevResult, ChebyshevSolver
from balance_monitor.core.contact import centroid_m
from balance_monitor.core.errors import InputError
from balance_monitor.core.margin import Margin
from balance_monitor.core.polygon import (FEASIBLE as REGION_FEASIBLE, PolygonComputer,
                                          STATUS_UNBOUNDED)
from balance_monitor.params.specs import (contact_candidates, ContactCandidate,
                                          ESTIMATOR_PARAMETERS, REGION_PARAMETERS,
                                          SOLVER_PARAMETERS, stage_values)
from balance_monitor.pipeline.rate_limit import RateLimit
from balance_monitor.pipeline.region_tracker import contact_sets_differ, RegionTracker
from balance_monitor.robot.contact_estimator import ContactEstimator
from balance_monitor.robot.robot_model import RobotModel, RobotModelError
from msg_conversions.common import MessageError, read_point, require_frame
from msg_conversions.contacts import contact_frames, contacts_to_cloud, read_contacts
from msg_conversions.diagnostics import ERROR, Health, OK, STALE, WARN
from msg_conversions.factory import MessageFactory
from msg_conversions.region import MarkerBuilder, MarkerScene, plane_height_m, polygon_stamped
from msg_conversions.sensor_inputs import (ForceReading, JointStateReader, read_odometry_pose,
                                           read_pose_stamped, read_wrench_stamped)
from msg_conversions.serialized import (float64_cdr, point_stamped_cdr, PointReading, read_float64,
                                        read_point_stamped)
import numpy as np

Output = Tuple[str, object]
# base_pose_type -> the reader of base_pose's bytes (see config.BASE_POSE_TYPES).
_BASE_POSE_READERS = {'pose_stamped': read_pose_stamped, 'odometry': read_odometry_pose}


class Stage:
    """
    What every stage has: a factory, the world frame, health and events.

    :param factory: builds the output messages.
    :param world_frame: frame_id of inputs and outputs.
    """

    def __init__(self, factory: MessageFactory, world_frame: str):
        """Start STALE, waiting for input."""
        self.factory = factory
        self.world_frame = world_frame
        self.health = Health()
        self.events: List[str] = []
        # Whether an output that only displays read (contacts/frames, region/markers) is
        # worth building: the nodes make it "does anything subscribe"; the replay writes all.
        self.wanted: Callable[[str], bool] = lambda topic: True

    def reject(self, error: Exception) -> None:
        """Note a dropped input: WARN with the reason."""
        self.health.update(WARN, f'rejected input: {error}')

    def drain_events(self) -> List[str]:
        """Return and forget the events since the last call."""
        events, self.events = self.events, []
        return events


class WeightedStage(Stage):
    """
    A stage that needs m g: from ``mass_kg``, or from robot_description when it is 0.

    :param mass_kg: robot mass [kg]; 0 takes it from robot_description.
    :param gravity_mps2: gravity [m/s^2].
    """

    def __init__(self, factory: MessageFactory, world_frame: str, mass_kg: float,
                 gravity_mps2: float):
        """Keep the mass source."""
        super().__init__(factory, world_frame)
        self.mass_parameter_kg = mass_kg
        self.mass_kg: Optional[float] = mass_kg or None
        self.gravity_mps2 = gravity_mps2
        self._urdf: Optional[str] = None
        self._description_mass_kg: Optional[float] = None
        if self.mass_kg is None:
            self.health.update(STALE, 'waiting for robot_description (or set the mass)')

    def set_weight(self, mass_kg: float, gravity_mps2: float) -> None:
        """Take new parameter values (mass 0: the mass from robot_description, once known)."""
        self.mass_parameter_kg = mass_kg
        self.gravity_mps2 = gravity_mps2
        self.mass_kg = mass_kg or self._description_mass_kg

    def on_robot_description(self, message) -> List[Output]:
        """
        Keep the URDF's mass, used while the mass parameter is 0; a bad URDF is an ERROR.

        A URDF without mass (no link has an ``<inertial>``) leaves the mass to the parameter.
        """
        if message.data == self._urdf:   # published again (a looping play): nothing new
            return []
        try:
            mass = RobotModel(message.data).mass_kg
        except RobotModelError as error:
            self.health.update(ERROR, f'robot_description rejected: {error}')
            return []
        self._urdf = message.data
        self._description_mass_kg = mass if mass > 0.0 else None
        if not self.mass_parameter_kg:
            self.mass_kg = self._description_mass_kg
            if self.mass_kg is not None:
                self.events.append(f'mass from robot_description: {mass:.3f} kg')
        return []

    def weight(self) -> Optional[Tuple[float, float]]:
        """Return (mass [kg], gravity [m/s^2]), or None (STALE or ERROR) while it is unknown."""
        if self.mass_kg is None:
            if self._urdf is None:
                self.health.update(STALE, 'waiting for robot_description (or set the mass)')
            else:
                self.health.update(ERROR, 'robot_description has no mass (no link has an '
                                          '<inertial>): set the mass parameter')
            return None
        return self.mass_kg, self.gravity_mps2

    def _read_contacts(self, data: bytes) -> Optional[tuple]:
        """Return (stamp, contacts, mass, gravity) of a serialized ``contacts``; None without m."""
        reading = read_contacts(data)
        require_frame(reading.frame_id, self.world_frame, 'contacts')
        weight = self.weight()
        return None if weight is None else (reading.stamp, reading.contacts) + weight

    def _read_point(self, data: bytes, topic: str) -> PointReading:
        """Return a serialized PointStamped, which must be in the world frame."""
        reading = read_point_stamped(data, topic)
        require_frame(reading.frame_id, self.world_frame, topic)
        return reading


class EstimatorStage(Stage):
    """
    contact_estimator: active contacts, their frames and the measured CoM.

    :param candidates: candidate contacts.
    :param fixed_base: the model has no floating base.
    :param input_timeout_s: sensor readings older than this are reported stale [s].
    :param ignore_unknown_joints: joint names the URDF lacks are skipped, not rejected.
    :param max_rate_hz: largest output rate, by joint-state stamps (0: every joint state) [Hz].
    :param base_pose_type: ``pose_stamped`` or ``odometry``: the type of ``base_pose``.
    """

    def __init__(self, factory: MessageFactory, world_frame: str,
                 candidates: Sequence[ContactCandidate], fixed_base: bool,
                 input_timeout_s: float, ignore_unknown_joints: bool = False,
                 max_rate_hz: float = 0.0, base_pose_type: str = 'pose_stamped'):
        """Start without a model."""
        super().__init__(factory, world_frame)
        self.candidates = tuple(candidates)
        self.fixed_base = fixed_base
        self.base_pose_type = base_pose_type
        self._read_base_pose = _BASE_POSE_READERS[base_pose_type]
        self.ignore_unknown_joints = ignore_unknown_joints
        self.input_timeout_s = input_timeout_s
        self.output_rate = RateLimit(max_rate_hz)
        self.estimator: Optional[ContactEstimator] = None
        self._urdf: Optional[str] = None
        self._first_joint_state_s: Optional[float] = None
        self._early_wrenches: Dict[str, ForceReading] = {}
        self._joint_states = JointStateReader()
        self.health.update(STALE, 'waiting for robot_description')

    def load_model(self, urdf: str) -> None:
        """
        Build the model and the estimator.

        :raises RobotModelError: the URDF does not parse, or lacks a contact frame.
        """
        model = RobotModel(urdf, fixed_base=self.fixed_base,
                           ignore_unknown_joints=self.ignore_unknown_joints)
        self.estimator = ContactEstimator(model, self.candidates, self.input_timeout_s)
        self._urdf = urdf
        # A new model starts as the first did: readings wait for its first joint state.
        self._first_joint_state_s = None
        self.output_rate.reset()
        self.events.append(f'robot model: {len(model.joint_names)} joints, '
                           f'{model.mass_kg:.2f} kg')
        self.health.update(STALE, 'waiting for joint_states')

    def update_candidates(self, candidates: Sequence[ContactCandidate],
                          input_timeout_s: float) -> None:
        """Take updated thresholds, sizes and timeout (contact states are kept)."""
        self.candidates = tuple(candidates)
        self.input_timeout_s = input_timeout_s
        if self.estimator is not None:
            self.estimator.update_candidates(self.candidates, input_timeout_s)

    def on_robot_description(self, message) -> List[Output]:
        """
        Build the model; a URDF that does not parse is an ERROR and the old model stays.

        The same URDF again (a looping play publishes it at every start) changes nothing.
        """
        if message.data == self._urdf:
            return []
        try:
            self.load_model(message.data)
        except RobotModelError as error:
            self.health.update(ERROR, f'robot_description rejected: {error}')
        return []

    def on_base_pose(self, data: bytes) -> List[Output]:
        """
        Take the base pose (world frame), a serialized PoseStamped or Odometry.

        An Odometry's ``child_frame_id`` must be the root link, or empty: the pose of another
        frame is not the base's.
        """
        if self.estimator is not None:
            reading = self._read_base_pose(data, 'base_pose')
            require_frame(reading.frame_id, self.world_frame, 'base_pose')
            root_link = self.estimator.model.root_link
            if reading.child_frame_id not in ('', root_link):
                raise MessageError(f'base_pose: child_frame_id {reading.child_frame_id!r} is '
                                   f"not the model's root link {root_link!r}: the pose must be "
                                   "the base's")
            self.estimator.set_base_pose(reading.position_m, reading.orientation_xyzw,
                                         reading.stamp.seconds)
        return []

    def on_wrench(self, contact: str, data: bytes) -> List[Output]:
        """Take a force reading, a serialized WrenchStamped (kept until the first joint state)."""
        if self.estimator is None:
            return []
        reading = read_wrench_stamped(data, f'{contact} wrench')
        if not self.estimator.has_joint_state:   # nothing to rotate it with yet
            self._early_wrenches[contact] = reading
            return []
        self._add_wrench(contact, reading)
        return []

    def _add_wrench(self, contact: str, reading: ForceReading) -> None:
        if self.estimator.add_wrench(contact, reading.frame_id, reading.force_n,
                                     reading.stamp.seconds):
            state = 'on' if self.estimator.is_active(contact) else 'off'
            self.events.append(f'contact {contact} {state}')

    def on_joint_state(self, data: bytes) -> List[Output]:
        """Estimate contacts, frames and CoM from a serialized JointState, stamped with it."""
        if self.estimator is None:
            return []
        joint_state = self._joint_states.read(data)
        stamp = joint_state.stamp
        self.estimator.set_joint_state(joint_state.names, joint_state.positions)
        if self._first_joint_state_s is None:
            self._first_joint_state_s = stamp.seconds
            for contact, reading in self._early_wrenches.items():
                try:
                    self._add_wrench(contact, reading)
                except InputError as error:
                    self.reject(error)
            self._early_wrenches.clear()
        unread = self.estimator.unread_sensors()
        missing = ([] if self.estimator.has_base_pose else ['base_pose']) + (
            [f'the wrenches of {", ".join(unread)}'] if unread else [])
        if missing and stamp.seconds - self._first_joint_state_s < self.input_timeout_s:
            # At start-up, inputs that have not come yet would make a contact set that is
            # wrong (often empty, or placed with the base at the origin): wait for them, for
            # input_timeout_s at most.
            self.health.update(STALE, f'waiting for {" and ".join(missing)}')
            return []
        if self.output_rate.held_back(stamp.seconds):   # the model has the joints; no output
            return []
        estimate = self.estimator.estimate(stamp.seconds)
        frame = self.world_frame
        active = ', '.join(contact.name for contact in estimate.contacts) or 'none'
        com_x, com_y, com_z = estimate.com_m.tolist()
        self.health.values = {'active_contacts': active,
                              'com_m': f'{com_x:.4f} {com_y:.4f} {com_z:.4f}'}
        # What each sensor reads along its contact's normal: a sign or frame mistake shows.
        for contact, force_n in self.estimator.normal_forces_n.items():
            self.health.values[f'{contact}_normal_force_n'] = f'{force_n:.1f}'
        never_set = self.estimator.model.never_set_joints
        if never_set:   # at their zero position: the CoM is off if the robot has them elsewhere
            self.health.values['joints_never_received'] = ', '.join(never_set)
        warnings = self._reversed_wrenches() + list(estimate.warnings)
        if not estimate.contacts:   # nothing can balance the robot: say why first
            warnings.insert(0, 'no active contact: every sensor reads below its force_on_n'
                            if self.candidates else
                            'no candidate contacts: contacts.names is empty')
        if warnings:
            self.health.update(WARN, '; '.join(warnings))
        else:
            self.health.update(OK, f'{len(estimate.contacts)} active contacts')
        outputs = [('contacts', contacts_to_cloud(stamp, frame, estimate.contacts,
                                                  estimate.contact_indices))]
        if self.wanted('contacts/frames'):
            outputs.append(('contacts/frames', contact_frames(stamp, frame, estimate.contacts)))
        outputs.append(('com', point_stamped_cdr(stamp, frame, estimate.com_m)))
        return outputs

    def _reversed_wrenches(self) -> List[str]:
        """Say which sensors read a pull beyond their threshold: a wrench the other way round."""
        forces_n = self.estimator.normal_forces_n
        return [f'{candidate.name} reads {forces_n[candidate.name]:.1f} N along its normal: '
                'is its wrench the other way round? (contacts.'
                f'{candidate.name}.wrench_on_robot: {str(not candidate.wrench_on_robot).lower()})'
                for candidate in self.candidates
                if candidate.name in forces_n and candidate.force_on_n > 0.0
                and forces_n[candidate.name] <= -candidate.force_on_n]


class SolverStage(WeightedStage):
    """
    chebyshev_solver: CoM target and radii of each contact set.

    :param solver: the Chebyshev solver (kept: warm-started between frames).
    :param max_solve_rate_hz: largest rate of the solves, by the contacts' stamps, but for
        contacts that changed since the last solve (one came or went or moved more than
        ``contact_tolerance``, or m g changed) and the first contacts after the first ``com``,
        solved at once (0: every contact set) [Hz].
    :param contact_tolerance: see
        :func:`~balance_monitor.pipeline.region_tracker.contact_sets_differ`.
    """

    def __init__(self, factory: MessageFactory, world_frame: str, solver: ChebyshevSolver,
                 mass_kg: float, gravity_mps2: float, max_solve_rate_hz: float = 0.0,
                 contact_tolerance: float = 0.0):
        """Start without a reference CoM."""
        super().__init__(factory, world_frame, mass_kg, gravity_mps2)
        self.solver = solver
        self.solve_rate = RateLimit(max_solve_rate_hz)
        self.reference_m: Optional[np.ndarray] = None
        self.result: Optional[ChebyshevResult] = None
        self.contact_tolerance = contact_tolerance
        # (the contacts, (mass, gravity), whether a reference CoM was known) at the last solve.
        self._solved: Optional[tuple] = None

    def on_com(self, data: bytes) -> List[Output]:
        """Keep the measured CoM (a serialized PointStamped) as the next solve's reference."""
        self.reference_m = self._read_point(data, 'com').point_m
        return []

    def on_contacts(self, data: bytes) -> List[Output]:
        """
        Solve; publish target and radii (radii 0 and no target when infeasible).

        Before the first ``com`` (the reference that makes the target unique, and its height)
        only the radii are published: they do not depend on it. Contacts that come sooner after
        the last solve than ``max_solve_rate`` allows give nothing, unless they changed (see
        :meth:`_changed_since_solve`).
        """
        read = self._read_contacts(data)
        if read is None:
            return []
        stamp, contacts, mass_kg, gravity_mps2 = read
        solved = (contacts, (mass_kg, gravity_mps2), self.reference_m is not None)
        if self.solve_rate.held_back(stamp.seconds, due=self._changed_since_solve(solved)):
            return []
        self._solved = solved
        reference = self.reference_m
        if reference is None:
            reference = centroid_m(contacts) if contacts else np.zeros(3)
        result = self.result = self.solver.solve(contacts, mass_kg, gravity_mps2, reference)
        self.health.values = {'status': result.status, 'radius_n': f'{result.radius_n:.3f}',
                              'com_radius_m': f'{result.r_com_m:.4f}',
                              'com_radius_bound': result.com_radius.bound,
                              'solve_time_us': f'{result.solve_time_s * 1e6:.0f}'}
        if not result.ok:
            self.health.update(ERROR, f'{result.status}: {result.message}')
            return self._radii(0.0, 0.0)
        radii = self._radii(result.radius_n, result.r_com_m)
        if self.reference_m is None:
            self.health.update(STALE, 'waiting for com (the measured CoM, reference of the '
                                      'target): radii published, no target yet')
            return radii
        if not result.message:   # feasible, the closest target, by the chosen solver
            self.health.update(OK, f'r = {result.radius_n:.1f} N, r_com = {result.r_com_m:.4f} m')
        else:
            self.health.update(WARN, f'{result.status}: {result.message}')
        return [('com_target', point_stamped_cdr(stamp, self.world_frame,
                                                 result.com_target_m))] + radii

    def _changed_since_solve(self, solved: tuple) -> bool:
        """
        Whether a solve is due whatever the rate: the last solve's answer is not for this one.

        So it is when a contact came or went, or moved more than ``contact_tolerance`` (as the
        region's polygon is recomputed), when m g changed, and at the first contacts after the
        first ``com`` (the first target).

        :param solved: ``(contacts, (mass, gravity), whether a reference CoM is known)``.
        """
        if not self.solve_rate.max_rate_hz or self._solved is None:
            return True
        contacts, weight, has_reference = solved
        solved_contacts, solved_weight, had_reference = self._solved
        return (weight, has_reference) != (solved_weight, had_reference) or \
            contact_sets_differ(solved_contacts, contacts, self.contact_tolerance)

    def _radii(self, radius_n: float, com_radius_m: float) -> List[Output]:
        return [('chebyshev/radius', float64_cdr(radius_n)),
                ('chebyshev/com_radius', float64_cdr(com_radius_m))]


class RegionStage(WeightedStage):
    """
    balance_region: polygon (recomputed when the contacts change), margins, markers.

    :param tracker: the polygon cache.
    :param markers_rate_hz: largest rate of ``region/markers`` (by input stamps) [Hz].
    :param input_timeout_s: the commanded CoM or the target is no longer drawn when none came
        for this long, by the measured CoM's stamps (the controller stopped sending it, the
        solver finds none) [s].
    """

    def __init__(self, factory: MessageFactory, world_frame: str, tracker: RegionTracker,
                 mass_kg: float, gravity_mps2: float, markers_rate_hz: float,
                 input_timeout_s: float):
        """Start with nothing known."""
        super().__init__(factory, world_frame, mass_kg, gravity_mps2)
        self.tracker = tracker
        self.markers_rate_hz = markers_rate_hz
        self.input_timeout_s = input_timeout_s
        self.markers = MarkerBuilder(world_frame)
        self.com_m: Optional[np.ndarray] = None
        self.target_m: Optional[np.ndarray] = None
        self.commanded_m: Optional[np.ndarray] = None
        # The measured CoM's stamp when the commanded CoM (its own stamp may be unset) and the
        # target last came.
        self._commanded_at_s: Optional[float] = None
        self._target_at_s: Optional[float] = None
        self._com_stamp_s: Optional[float] = None
        self.com_radius_m = 0.0
        self.margin: Optional[Margin] = None
        # The polygon last judged, and what it alone says (see _judge).
        self._region_health: tuple = (None, STALE, '')
        self._markers_stamp_s: Optional[float] = None

    def on_contacts(self, data: bytes) -> List[Output]:
        """
        Recompute the polygon when the contact set changed, and publish it then.

        No contact gives an empty region (ERROR): an empty polygon is published, so that the
        latched one is not the last set's, and no margin until contacts return.
        """
        read = self._read_contacts(data)
        if read is None:
            return []
        stamp, contacts, mass_kg, gravity_mps2 = read
        changed = self.tracker.update(contacts, mass_kg, gravity_mps2)
        polygon = self.tracker.polygon
        if polygon.is_empty:   # no region (no contact, or none balances): no target to show
            self.target_m = None
        self.health.values = {'status': polygon.status, 'vertices': str(len(polygon.vertices_m)),
                              'area_m2': f'{polygon.area_m2:.4f}',
                              'compute_time_ms': f'{polygon.compute_time_s * 1e3:.2f}'}
        self._judge()
        if not changed:
            return []
        return [('region/polygon', polygon_stamped(self.factory, stamp, self.world_frame,
                                                   polygon, plane_height_m(contacts)))]

    def on_com(self, data: bytes) -> List[Output]:
        """Publish the measured CoM's margin, and the markers at most at markers_rate."""
        reading = self._read_point(data, 'com')
        self.com_m = reading.point_m
        stamp = reading.stamp
        self._com_stamp_s = stamp.seconds
        self.commanded_m, self._commanded_at_s = self._aged(self.commanded_m,
                                                            self._commanded_at_s, stamp.seconds)
        self.target_m, self._target_at_s = self._aged(self.target_m, self._target_at_s,
                                                      stamp.seconds)
        outputs: List[Output] = []
        self.margin = self.tracker.margin(self.com_m, self.target_m, self.com_radius_m)
        if self.margin is not None and self.margin.distance_m is not None:
            outputs.append(('region/margin', float64_cdr(self.margin.distance_m)))
            self.health.values['margin_m'] = f'{self.margin.distance_m:.4f}'
            self._judge()
        if (self._markers_stamp_s is None or not 0.0 <= stamp.seconds - self._markers_stamp_s
                < 1.0 / self.markers_rate_hz) and self.wanted('region/markers'):
            self._markers_stamp_s = stamp.seconds
            outputs.append(('region/markers', self.markers.build(stamp, MarkerScene(
                self.tracker.polygon, self.tracker.contacts, self.com_m, self.target_m,
                self.commanded_m, self.com_radius_m))))
        return outputs

    def _aged(self, point_m: Optional[np.ndarray], came_at_s: Optional[float],
              now_s: float) -> tuple:
        """Return ``(point, when it came)``, the point None once it is input_timeout_s old."""
        if point_m is None:
            return None, came_at_s
        if came_at_s is None:   # it came before the first measured CoM
            return point_m, now_s
        if abs(now_s - came_at_s) > self.input_timeout_s:
            return None, came_at_s
        return point_m, came_at_s

    def _judge(self) -> None:
        """Set the health from the region and the measured CoM's last margin."""
        polygon = self.tracker.polygon
        if self._region_health[0] is not polygon:   # worded once per polygon, not per frame
            self._region_health = (polygon, *self._region_verdict(polygon))
        _, level, message = self._region_health
        distance_m = None if self.margin is None else self.margin.distance_m
        if level == OK and distance_m is not None and distance_m < 0.0:
            level, message = WARN, (f'the measured CoM is {-distance_m * 1e3:.1f} mm outside '
                                    'the region: statically unbalanced')
        self.health.update(level, message)

    def _region_verdict(self, polygon) -> Tuple[int, str]:
        """Return the level and reason a polygon alone gives."""
        if polygon.status == REGION_FEASIBLE:
            return OK, (f'region of {len(self.tracker.contacts)} contacts, '
                        f'{polygon.area_m2:.4f} m^2')
        if polygon.status == STATUS_UNBOUNDED:
            return WARN, polygon.message or 'unbounded region (clipped)'
        return ERROR, f'{polygon.status}: {polygon.message}'

    def on_target(self, data: bytes) -> List[Output]:
        """Publish the target's margin (the target a serialized PointStamped)."""
        target = self._read_point(data, 'com_target').point_m
        outputs = self._margin_output('region/target_margin', target)
        if outputs:
            self.target_m, self._target_at_s = target, self._com_stamp_s
        return outputs

    def on_com_radius(self, data: bytes) -> List[Output]:
        """Keep r_com (a serialized Float64) for the circle."""
        value = read_float64(data, 'chebyshev/com_radius')
        if not np.isfinite(value) or value < 0.0:
            raise MessageError(f'chebyshev/com_radius: {value} is not a radius')
        self.com_radius_m = value
        return []

    def on_commanded(self, message) -> List[Output]:
        """
        Publish the commanded CoM's margin; keep it for the markers.

        It is drawn until ``input_timeout_s`` of measured-CoM stamps pass without one.
        """
        require_frame(message.header.frame_id, self.world_frame, 'com_commanded')
        self.commanded_m = read_point(message, 'com_commanded')
        self._commanded_at_s = self._com_stamp_s
        return self._margin_output('region/commanded_margin', self.commanded_m)

    def _margin_output(self, topic: str, point_m) -> List[Output]:
        """Return a point's margin on ``topic``; nothing without a region (none yet, empty)."""
        result = self.tracker.margin(point_m)
        if result is None or result.distance_m is None:
            return []
        return [(topic, float64_cdr(result.distance_m))]


def build_estimator_stage(factory: MessageFactory, lookup) -> EstimatorStage:
    """
    Return the estimator stage for parameter values (a ``name -> value`` lookup).

    :raises ConfigError: an invalid value.
    """
    values = stage_values(ESTIMATOR_PARAMETERS, lookup)
    return EstimatorStage(factory, values['world_frame'], contact_candidates(lookup),
                          values['fixed_base'], values['input_timeout_s'],
                          values['ignore_unknown_joints'], values['max_rate'],
                          values['base_pose_type'])


def build_solver_stage(factory: MessageFactory, lookup) -> SolverStage:
    """Return the solver stage for parameter values; raise ConfigError if invalid."""
    values = stage_values(SOLVER_PARAMETERS, lookup)
    return SolverStage(factory, values['world_frame'],
                       ChebyshevSolver(values['solver'], values['radius_tolerance']),
                       values['mass'], values['gravity'], values['max_solve_rate'],
                       values['contact_tolerance'])


def build_region_tracker(values: dict) -> RegionTracker:
    """Return the polygon cache for validated region parameters."""
    return RegionTracker(PolygonComputer(values['solver'], values['precision']),
                         values['contact_tolerance'])


def build_region_stage(factory: MessageFactory, lookup) -> RegionStage:
    """Return the region stage for parameter values; raise ConfigError if invalid."""
    values = stage_values(REGION_PARAMETERS, lookup)
    return RegionStage(factory, values['world_frame'], build_region_tracker(values),
                       values['mass'], values['gravity'], values['markers_rate'],
                       values['input_timeout_s'])
