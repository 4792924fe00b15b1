"""Damped least-squares inverse kinematics (Levenberg-Marquardt) with joint limits.

The error of a tool frame against a target is a 6-vector in the world frame: position
error (m), then orientation error (rad) weighed by ``orientation_weight_m_per_rad``.
With a free tool axis, only that axis must match; rotation about it is free.
The damping follows Sugihara (2011): λ = ½‖e‖² + ``damping``, robust far from the
target and fast near it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.kinematics.arm import ArmModel
from core.model.transforms import AXES


@dataclass(frozen=True, slots=True)
class IkOptions:
    """Settings of the IK solve.

    ``max_iterations``: per frame when warm-started; ``first_frame_iterations`` for each
    seeded start of a trajectory's first frame. A solve stops when the frame is within
    ``converged_fraction`` of the tolerances, or when the weighted error improves by
    less than ``min_improvement`` (relative) in an iteration. ``max_step_rad`` bounds
    each joint's change per iteration (rad).
    """

    max_iterations: int = 30
    first_frame_iterations: int = 80
    damping: float = 1e-6
    orientation_weight_m_per_rad: float = 0.1
    converged_fraction: float = 0.5
    min_improvement: float = 0.01
    max_step_rad: float = 0.6


ANY_ORIENTATION_RAD = math.pi  # an orientation tolerance this wide lets the tool turn freely


def orientation_weight(options: IkOptions, tolerance_rad: float) -> float:
    """The weight (m/rad) of the orientation error in the solve and its scores:
    ``options.orientation_weight_m_per_rad``, or 0 when any orientation is within the
    tolerance (the tool may point anywhere: the solve is for the position alone)."""
    return 0.0 if tolerance_rad >= ANY_ORIENTATION_RAD else options.orientation_weight_m_per_rad


@dataclass(frozen=True, slots=True)
class IkResult:
    """One frame's solution: joint values (rad) and the remaining errors (m, rad)."""

    q_rad: NDArray[np.float64]
    position_error_m: float
    orientation_error_rad: float
    iterations: int


class IkSolver:
    """Solves one built arm's tool frame to targets; holds no state between calls."""

    def __init__(
        self,
        arm: ArmModel,
        options: IkOptions,
        position_tolerance_m: float,
        orientation_tolerance_rad: float,
        free_axis: str | None,
    ) -> None:
        self.arm = arm
        self.options = options
        self.tol_p = position_tolerance_m
        self.tol_o = orientation_tolerance_rad
        self.axis = AXES[free_axis] if free_axis else None

    def errors(self, q: NDArray[np.float64], target: NDArray[np.float64]) -> tuple[float, float]:
        """Position (m) and orientation (rad) error of the tool at ``q`` against target."""
        arm = self.arm
        pin.framesForwardKinematics(arm.model, arm.data, q)
        pose = arm.data.oMf[arm.tcp_frame]
        e_p = target[:3, 3] - pose.translation
        return float(math.sqrt(e_p @ e_p)), self._orientation_error(pose.rotation, target)[1]

    def _orientation_error(
        self, rotation: NDArray[np.float64], target: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], float]:
        if self.axis is None:
            e_o = pin.log3(target[:3, :3] @ rotation.T)
            return e_o, float(math.sqrt(e_o @ e_o))
        k = self.axis
        ax, ay, az = float(rotation[0, k]), float(rotation[1, k]), float(rotation[2, k])
        bx, by, bz = float(target[0, k]), float(target[1, k]), float(target[2, k])
        cross = np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])
        s = math.sqrt(float(cross @ cross))
        angle = math.atan2(s, ax * bx + ay * by + az * bz)
        if s < 1e-12:
            if angle < 1.0:
                return np.zeros(3), 0.0
            # antiparallel: turn about any axis normal to the tool axis
            normal = np.array([0.0, az, -ay]) if abs(ax) < 0.9 else np.array([-az, 0.0, ax])
            return normal / math.sqrt(float(normal @ normal)) * angle, angle
        return cross * (angle / s), angle

    def solve(
        self, target: NDArray[np.float64], q_start: NDArray[np.float64], max_iterations: int
    ) -> IkResult:
        """Solve for the tool frame at ``target`` (4x4, world), starting at ``q_start``."""
        arm, opt = self.arm, self.options
        model, data, fid = arm.model, arm.data, arm.tcp_frame
        w = orientation_weight(opt, self.tol_o)
        done_p = self.tol_p * opt.converged_fraction
        done_o = self.tol_o * opt.converged_fraction
        lower, upper, limited = arm.lower_rad, arm.upper_rad, arm.limited.any()
        nq = arm.nq
        if nq == 0:
            p_err, o_err = self.errors(q_start, target)
            return IkResult(q_start.copy(), p_err, o_err, 0)
        q = q_start.copy()
        best_q, best_p, best_o, best_w = q.copy(), math.inf, math.inf, math.inf
        e = np.empty(6)
        previous = math.inf
        iterations = 0
        for iterations in range(1, max_iterations + 1):
            jacobian = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            jacobian = jacobian.reshape(6, nq)  # pinocchio squeezes a 1-DoF Jacobian
            pose = data.oMf[fid]
            e[:3] = target[:3, 3] - pose.translation
            e_o, o_err = self._orientation_error(pose.rotation, target)
            e[3:] = w * e_o
            p_err = float(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
            weighted = p_err + w * o_err
            if weighted < best_w:
                best_q, best_p, best_o, best_w = q.copy(), p_err, o_err, weighted
            if p_err <= done_p and o_err <= done_o:
                break
            if weighted > previous * (1.0 - opt.min_improvement) and iterations > 2:
                break
            previous = weighted
            jacobian[3:] *= w
            if self.axis is not None:
                a = pose.rotation[:, self.axis]
                jacobian[3:] -= np.outer(a, a @ jacobian[3:])
            lam = 0.5 * float(e @ e) + opt.damping
            step = _damped_step(jacobian, e, lam)
            if limited:
                step = _bound_step(jacobian, e, lam, q, step, lower, upper)
            biggest = float(np.abs(step).max())
            if biggest > opt.max_step_rad:
                step *= opt.max_step_rad / biggest
            q += step
            if limited:
                np.clip(q, lower, upper, out=q)
        return IkResult(best_q, best_p, best_o, iterations)


def _damped_step(
    jacobian: NDArray[np.float64], e: NDArray[np.float64], lam: float
) -> NDArray[np.float64]:
    """The LM step (JᵀJ + λI)⁻¹ Jᵀe."""
    hessian = jacobian.T @ jacobian
    hessian.flat[:: hessian.shape[0] + 1] += lam
    return np.asarray(np.linalg.solve(hessian, jacobian.T @ e))


def _bound_step(
    jacobian: NDArray[np.float64],
    e: NDArray[np.float64],
    lam: float,
    q: NDArray[np.float64],
    step: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> NDArray[np.float64]:
    """A step that takes joints past their limits, mended: those joints move to the
    limit and the others are solved again for the error that leaves
    (`core.kinematics.lm_kernel._bound_step`, the compiled solver's rule)."""
    target = q + step
    held = (target < lower) | (target > upper)
    if not held.any():
        return step
    out = np.clip(target, lower, upper) - q
    out[~held] = 0.0
    rest = e - jacobian[:, held] @ out[held]
    out[~held] = _damped_step(jacobian[:, ~held], rest, lam)
    return out
