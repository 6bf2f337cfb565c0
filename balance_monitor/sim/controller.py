# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Quasi-static whole-body control: differential IK and gravity-compensation feed-forward.

The IK is a small hand-written CLIK (closed-loop inverse kinematics: one damped, weighted
Gauss-Newton step per controller update) on the pinocchio model, not pink: the tasks are few
and fixed (every active contact frame held at its pose, the CoM, the base orientation, a
reference posture), no inequality besides joint limits (an active set: a joint at its limit
that the step pushes further is frozen) is needed at quasi-static speeds, and one 38 x 38
linear solve costs ~20 us where a QP per step would cost ~1 ms and a solver dependency
(a whole update, kinematics and feed-forward included, ~0.6 ms at 100 Hz). Weights set the
priorities: contacts 10^4, CoM 100, base orientation 0.1, posture 0.01 (a CoM beyond reach
is approached, the contacts stay put).

The feed-forward is the joint torque that holds the commanded posture statically: with g(q)
pinocchio's generalized gravity and J_c the stacked contact Jacobians (local, at the contact
frames), the contact wrenches f (each in its contact frame, at its centre) balance the base
rows ``J_c,base^T f = g_base``, and the joints get ``tau = g_joints - J_c,joints^T f``. The
distribution is friction aware, as a multi-contact balance controller's: a small QP (DAQP,
warm-started while the contact set holds) over the same contact wrench cones as the monitor's
(:func:`balance_monitor.core.equilibrium.build_equilibrium` of the contacts of the monitor's
parameter file, at the commanded contact poses and about the commanded CoM: friction
pyramids, centres of pressure, yaw moments, normal-force ceilings), for the wrenches closest
(weighted) to a preferred distribution (each contact's preload along its normal). The costs
favour the contact centres (moments cost :data:`MOMENT_COST`), normal forces (tangential ones
cost a task's ``tangent_cost``, a hand's much more than a foot's: its friction is the last
resort) and the feet (a hand costs its task's ``cost``); a contact's tangential cost also
grows as the last distribution loaded it less, so that friction goes where the normal force
is (one reweighting step per update). Each contact keeps at least its ``min_normal_n`` (a
foot stays loaded, a hand pressed) while such a distribution exists, and only the cones'
own bounds near the region's edge. When no wrench in the cones balances gravity (the
commanded CoM is outside the static region), the unconstrained weighted least-squares
distribution is used instead: the robot then asks its contacts for what they cannot give,
and falls. The QPs cost ~0.1 ms of a ~0.6 ms update.
"""

from dataclasses import dataclass
from typing import Dict, Optional, Sequence

from balance_monitor.core.contact import Contact
from balance_monitor.core.equilibrium import build_equilibrium, equilibrium_matrix
from balance_monitor.core.qp_backends import (DaqpBackend, EVERYTHING, HESSIAN, INFINITY, MATRIX,
                                              QpProblem)
from balance_monitor.core.status import Status
from balance_monitor.robot.candidates import ContactCandidate
from balance_monitor.sim.robot import PinocchioRobot
import numpy as np
import pinocchio as pin

CONTACT_WEIGHT = 10000.0
COM_WEIGHT = 100.0
BASE_WEIGHT = 0.1
POSTURE_WEIGHT = 0.01
DAMPING = 1e-6
# Feed-forward distribution: cost of a contact's moments against its forces [1/m^2], so
# that loads go to the contact centres; hands cost more than feet (weight per contact).
MOMENT_COST = 100.0
# ... and of tangential forces against normal ones: internal forces that need no friction
# (the default of a task's ``tangent_cost``).
TANGENT_COST = 10.0
# Joint limits are kept this far inside [rad].
LIMIT_MARGIN_RAD = 0.01
# A contact's tangential cost grows as its load falls, down to this load [N].
LOAD_FLOOR_N = 20.0
# Gravity of the feed-forward's equilibrium model [m/s^2] (pinocchio's model.gravity).
GRAVITY_MPS2 = 9.81
# What a warm-started distribution QP changes from one update to the next.
_DISTRIBUTION_CHANGES = frozenset((MATRIX, HESSIAN))


@dataclass
class ContactTask:
    """
    A contact frame the IK holds.

    :ivar name: contact name; the pinocchio frame is ``contact_<name>``.
    :ivar target: the frame's pose to hold, world frame.
    :ivar normal_only: hold the position and the z axis only (free about the normal).
    :ivar preload_n: normal force the feed-forward asks of it [N].
    :ivar cost: relative cost of its wrench in the feed-forward distribution.
    :ivar tangent_cost: cost of its tangential forces against its normal force: a hand's
        friction is used only where the feet cannot hold the robot alone.
    :ivar min_normal_n: the distribution keeps its normal force at least this [N] while it
        can (near the region's edge it may not).
    :ivar geometry: the monitor's contact (friction, rectangle, normal-force ceiling): its
        wrench cone bounds the feed-forward's wrench; None: unbounded (least squares only).
    """

    name: str
    target: pin.SE3
    normal_only: bool = False
    preload_n: float = 0.0
    cost: float = 1.0
    geometry: Optional[ContactCandidate] = None
    tangent_cost: float = TANGENT_COST
    min_normal_n: float = 0.0


class WholeBodyController:
    """
    The CLIK and the feed-forward on one pinocchio model.

    :param robot: the model.
    :param q_reference: the posture task's reference (pinocchio configuration).
    """

    def __init__(self, robot: PinocchioRobot, q_reference: np.ndarray):
        """Take the model and the reference posture."""
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.q_reference = q_reference.copy()
        self.base_rotation = pin.Quaternion(q_reference[3:7]).toRotationMatrix()
        self.lower = self.model.lowerPositionLimit.copy() + LIMIT_MARGIN_RAD
        self.upper = self.model.upperPositionLimit.copy() - LIMIT_MARGIN_RAD
        self.lower[:7], self.upper[:7] = -np.inf, np.inf
        self.tasks: Sequence[ContactTask] = ()
        self._force_cost = np.array([TANGENT_COST, TANGENT_COST, 1.0])
        self._frame_ids: Dict[str, int] = {}
        # Each contact's normal force in the last feed-forward's distribution [N].
        self.desired_normal_n: Dict[str, float] = {}
        # ... and its force, world frame [N].
        self.desired_force_n: Dict[str, np.ndarray] = {}
        # ... and its wrench (force, moment) in its contact frame, at its centre [N, N m].
        self.desired_wrenches: Dict[str, np.ndarray] = {}
        # Whether the last distribution lay in the contacts' cones (False: least squares).
        self.distribution_feasible = True
        self._problems = None
        self._backends = None
        self._equilibrium = None
        # Joints the IK leaves at the reference (the grippers).
        self._frozen = np.zeros(self.model.nv, dtype=bool)
        for name in robot.joint_names:
            if name.startswith('gripper_'):
                self._frozen[robot.v_index[name]] = True

    def set_tasks(self, tasks: Sequence[ContactTask]) -> None:
        """Set the contact frames to hold."""
        self.tasks = tuple(tasks)
        self._frame_ids = {task.name: self.robot.frame_id(f'contact_{task.name}')
                           for task in self.tasks}
        self._problems = None

    def ik_step(self, q: np.ndarray, com_target_m: Optional[np.ndarray]) -> np.ndarray:
        """
        Return q after one CLIK step toward the tasks.

        :param q: current commanded configuration.
        :param com_target_m: CoM target, world frame [m]; None: no CoM task.
        """
        return self.update(q, com_target_m, feed_forward=False)[0]

    def update(self, q: np.ndarray, com_target_m: Optional[np.ndarray],
               feed_forward: bool = True):
        """
        Return q after one CLIK step, and the feed-forward joint torques at q [N m].

        :param q: current commanded configuration.
        :param com_target_m: CoM target, world frame [m]; None: no CoM task.
        :param feed_forward: compute the torques (else None): one kinematics pass for both.
        """
        model, data = self.model, self.data
        nv = model.nv
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        diagonal = np.full(nv, DAMPING)
        diagonal[6:] += POSTURE_WEIGHT
        diagonal[3:6] += BASE_WEIGHT
        gradient = np.zeros(nv)
        gradient[6:] = POSTURE_WEIGHT * pin.difference(model, q, self.q_reference)[6:]
        base = pin.Quaternion(q[3:7]).toRotationMatrix()
        gradient[3:6] = BASE_WEIGHT * pin.log3(base.T @ self.base_rotation)
        hessian = np.diag(diagonal)
        local_jacobians = []
        for task in self.tasks:
            frame_id = self._frame_ids[task.name]
            error = pin.log6(data.oMf[frame_id].actInv(task.target)).vector
            jacobian = pin.getFrameJacobian(model, data, frame_id, pin.ReferenceFrame.LOCAL)
            local_jacobians.append(jacobian)
            if task.normal_only:
                error, jacobian = error[:5], jacobian[:5]
            hessian += CONTACT_WEIGHT * (jacobian.T @ jacobian)
            gradient += CONTACT_WEIGHT * (jacobian.T @ error)
        if com_target_m is not None:
            com_jacobian = pin.jacobianCenterOfMass(model, data, q, False)
            error = np.asarray(com_target_m) - data.com[0]
            hessian += COM_WEIGHT * (com_jacobian.T @ com_jacobian)
            gradient += COM_WEIGHT * (com_jacobian.T @ error)
        torques = self._feed_forward(q, local_jacobians) if feed_forward else None
        # Joints at a limit that the step pushes further are frozen and the step solved again
        # (an active set; clipping alone would stall the other tasks).
        frozen = self._frozen.copy()
        at_lower = np.zeros(nv, dtype=bool)
        at_upper = np.zeros(nv, dtype=bool)
        at_lower[6:] = q[7:] <= self.lower[7:] + 1e-6
        at_upper[6:] = q[7:] >= self.upper[7:] - 1e-6
        for _ in range(4):
            reduced_hessian = hessian.copy()
            reduced_gradient = gradient.copy()
            reduced_hessian[frozen, :] = 0.0
            reduced_hessian[:, frozen] = 0.0
            reduced_hessian[frozen, frozen] = 1.0
            reduced_gradient[frozen] = 0.0
            step = np.linalg.solve(reduced_hessian, reduced_gradient)
            pushing = ((at_lower & (step < 0.0)) | (at_upper & (step > 0.0))) & ~frozen
            if not pushing.any():
                break
            frozen |= pushing
        return np.clip(pin.integrate(model, q, step), self.lower, self.upper), torques

    def solve(self, q: np.ndarray, com_target_m: Optional[np.ndarray],
              iterations: int = 200, tolerance: float = 1e-9) -> np.ndarray:
        """Return q after CLIK steps until converged (the initial posture)."""
        for _ in range(iterations):
            q_next = self.ik_step(q, com_target_m)
            moved = np.linalg.norm(pin.difference(self.model, q, q_next))
            q = q_next
            if moved < tolerance:
                break
        return q

    def task_errors(self, q: np.ndarray) -> Dict[str, float]:
        """Return each contact task's position error [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return {task.name: float(np.linalg.norm(
            self.data.oMf[self._frame_ids[task.name]].translation - task.target.translation))
            for task in self.tasks}

    def feed_forward(self, q: np.ndarray) -> np.ndarray:
        """
        Return the joint torques that hold q statically on the contacts (nv - 6) [N m].

        :param q: the commanded configuration.
        """
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return self._feed_forward(q, [
            pin.getFrameJacobian(self.model, self.data, self._frame_ids[task.name],
                                 pin.ReferenceFrame.LOCAL) for task in self.tasks])

    def _feed_forward(self, q: np.ndarray, local_jacobians) -> np.ndarray:
        """Return the feed-forward at q from the contacts' local Jacobians (kinematics done)."""
        model, data = self.model, self.data
        gravity = pin.computeGeneralizedGravity(model, data, q)
        if not self.tasks:
            return gravity[6:].copy()
        rotations = [data.oMf[self._frame_ids[task.name]].rotation for task in self.tasks]
        local = np.vstack(local_jacobians)
        preferred = np.zeros(6 * len(self.tasks))
        preferred[2::6] = [task.preload_n for task in self.tasks]
        # Costs in each contact frame: tangential forces, moments; a hand's all the more.
        weights = np.concatenate([
            np.array([task.tangent_cost, task.tangent_cost, 1.0] + [MOMENT_COST] * 3)
            * task.cost
            for task in self.tasks])
        # Tangential forces cost more on a contact that the last distribution loaded less:
        # each carries friction in proportion to its normal force, none nears its cone's
        # edge long before the others (one step of an iteratively reweighted QP).
        share = self.robot.mass_kg * GRAVITY_MPS2 / len(self.tasks)
        loads = np.array([max(self.desired_normal_n.get(task.name, share), LOAD_FLOOR_N)
                          for task in self.tasks])
        weights[0::6] *= share / loads
        weights[1::6] *= share / loads
        wrenches = self._distribute(q, rotations, preferred, weights)
        self.distribution_feasible = wrenches is not None
        if wrenches is None:
            base = local[:, :6].T
            residual = gravity[:6] - base @ preferred
            spread = base.T / weights[:, None]
            wrenches = preferred + spread @ np.linalg.solve(base @ spread, residual)
        self.desired_force_n = {task.name: rotation @ wrenches[6 * index:6 * index + 3]
                                for index, (task, rotation) in enumerate(zip(self.tasks,
                                                                             rotations))}
        self.desired_normal_n = {task.name: float(wrenches[6 * index + 2])
                                 for index, task in enumerate(self.tasks)}
        self.desired_wrenches = {task.name: wrenches[6 * index:6 * index + 6].copy()
                                 for index, task in enumerate(self.tasks)}
        return gravity[6:] - local[:, 6:].T @ wrenches

    def _distribute(self, q: np.ndarray, rotations, preferred: np.ndarray,
                    weights: np.ndarray) -> Optional[np.ndarray]:
        """
        Return the contact wrenches in the monitor's cones closest to the preferred ones.

        Each wrench is in its contact frame, at the frame's origin (the rectangle's centre),
        stacked ``(f, tau)`` per task [N, N m]; None when some task has no cone, or no
        wrench in the cones balances gravity at q (the CoM outside the static region).
        """
        if any(task.geometry is None for task in self.tasks):
            return None
        poses = [_Pose(self.data.oMf[self._frame_ids[task.name]].translation, rotation)
                 for task, rotation in zip(self.tasks, rotations)]
        # Moments about the commanded CoM: the robot's equilibrium at q (the base rows of
        # its dynamics), normalised by its weight.
        com_m = pin.centerOfMass(self.model, self.data, q, False)
        if self._problems is None:
            # The cones depend on the contact set only: built once per set of tasks.
            contacts = [Contact(task.name, tuple(pose.position_m.tolist()),
                                tuple(pin.Quaternion(pose.rotation).coeffs().tolist()),
                                task.geometry.friction, task.geometry.half_length_m,
                                task.geometry.half_width_m, task.geometry.max_normal_force_n)
                        for task, pose in zip(self.tasks, poses)]
            self._equilibrium = build_equilibrium(contacts, self.robot.mass_kg, GRAVITY_MPS2,
                                                  com_m)
            self._problems = [self._problem_of(weights, preferred, floors)
                              for floors in (True, False)]
            self._backends = [DaqpBackend(), DaqpBackend()]
            changed = EVERYTHING
        else:
            changed = _DISTRIBUTION_CHANGES
        equilibrium = self._equilibrium
        grasp = equilibrium_matrix(poses, com_m, equilibrium.layout)[:, 2:]
        # First with each contact's floor (a foot keeps MIN_FOOT_FORCE_N, a hand its
        # preload); near the region's edge, where no such distribution exists, without.
        for problem, backend in zip(self._problems, self._backends):
            problem.matrix[:6] = grasp
            np.fill_diagonal(problem.hessian, weights)
            solution = backend.solve(problem, changed)
            if solution.status == Status.OPTIMAL:
                break
        if solution.status != Status.OPTIMAL:
            return None
        return solution.x * equilibrium.weight_n

    def _problem_of(self, weights: np.ndarray, preferred: np.ndarray,
                    floors: bool) -> QpProblem:
        """
        Return the distribution QP over the equilibrium model's cones.

        :param floors: each task's normal force at least its ``min_normal_n`` (else >= 0,
            the cone's own bound).
        """
        equilibrium = self._equilibrium
        rows = equilibrium.cone_matrix.shape[0]
        size = equilibrium.wrench_count
        rhs = equilibrium.equilibrium_rhs()
        equality = np.zeros(6 + rows, dtype=bool)
        equality[:6] = True
        variable_lower = np.full(size, -INFINITY)
        if floors:
            variable_lower[2::6] = [task.min_normal_n / equilibrium.weight_n
                                    for task in self.tasks]
        # 1/2 (w - w0)' W (w - w0), w in units of m g.
        return QpProblem(np.diag(weights), -weights * preferred / equilibrium.weight_n,
                         np.vstack([equilibrium.grasp, equilibrium.cone_matrix]),
                         np.concatenate([rhs, np.full(rows, -INFINITY)]),
                         np.concatenate([rhs, equilibrium.cone_bound]), equality,
                         variable_lower, np.full(size, INFINITY))


@dataclass
class _Pose:
    """A contact frame's pose, as :func:`equilibrium_matrix` reads a contact."""

    position_m: np.ndarray
    rotation: np.ndarray
