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
pinocchio's generalized gravity and J_c the stacked contact Jacobians (world-aligned, at the
contact frames), the contact wrenches f solve the base rows ``J_c,base^T f = g_base``, the
one closest (weighted) to a preferred distribution (each contact's preload along its
normal), and the joints get ``tau = g_joints - J_c,joints^T f``. The costs favour the contact
centres (moments cost :data:`MOMENT_COST`), normal forces (tangential ones cost
:data:`TANGENT_COST`) and the feet (a hand costs its task's ``cost``).
"""

from dataclasses import dataclass
from typing import Dict, Optional, Sequence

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
# ... and of tangential forces against normal ones: internal forces that need no friction.
TANGENT_COST = 10.0
# Joint limits are kept this far inside [rad].
LIMIT_MARGIN_RAD = 0.01


@dataclass
class ContactTask:
    """
    A contact frame the IK holds.

    :ivar name: contact name; the pinocchio frame is ``contact_<name>``.
    :ivar target: the frame's pose to hold, world frame.
    :ivar normal_only: hold the position and the z axis only (free about the normal).
    :ivar preload_n: normal force the feed-forward asks of it [N].
    :ivar cost: relative cost of its wrench in the feed-forward distribution.
    """

    name: str
    target: pin.SE3
    normal_only: bool = False
    preload_n: float = 0.0
    cost: float = 1.0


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
        jacobians, preferred, inverse_costs = [], [], []
        for task, local in zip(self.tasks, local_jacobians):
            rotation = data.oMf[self._frame_ids[task.name]].rotation
            # World-aligned at the contact frame: both halves of the local Jacobian turned.
            jacobians.append(np.vstack([rotation @ local[:3], rotation @ local[3:]]))
            wrench = np.zeros(6)
            wrench[:3] = rotation[:, 2] * task.preload_n
            preferred.append(wrench)
            # Costs in the contact frame (tangential forces, moments), turned to the world.
            inverse = np.zeros((6, 6))
            inverse[:3, :3] = (rotation / self._force_cost) @ rotation.T / task.cost
            inverse[3:, 3:] = np.eye(3) / (MOMENT_COST * task.cost)
            inverse_costs.append(inverse)
        jacobian = np.vstack(jacobians)
        preferred = np.concatenate(preferred)
        count = len(self.tasks)
        inverse_cost = np.zeros((6 * count, 6 * count))
        for index, inverse in enumerate(inverse_costs):
            inverse_cost[6 * index:6 * index + 6, 6 * index:6 * index + 6] = inverse
        base = jacobian[:, :6].T
        residual = gravity[:6] - base @ preferred
        spread = inverse_cost @ base.T
        wrenches = preferred + spread @ np.linalg.solve(base @ spread, residual)
        self.desired_force_n = {task.name: wrenches[6 * index:6 * index + 3].copy()
                                for index, task in enumerate(self.tasks)}
        self.desired_normal_n = {
            task.name: float(self.desired_force_n[task.name]
                             @ data.oMf[self._frame_ids[task.name]].rotation[:, 2])
            for task in self.tasks}
        return gravity[6:] - jacobian[:, 6:].T @ wrenches
