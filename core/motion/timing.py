"""Timing a joint path: time-optimal under speed and torque-speed limits (TOPP-RA).

The joint path is a C2 cubic spline through the IK solutions of a trajectory's
frames, parametrised by joint-space chord length; the motion starts and ends at rest.
On a dense path (more frames than `TimingOptions.exact_knots`, frames closer together
than the tolerance) the IK solutions form a staircase: a frame still within tolerance of
the last solution keeps it, the next one steps; a spline through every step zig-zags
(a 918-frame outline was timed at 20 s instead of 2.6 s, and missed its frames in
simulation by 24 mm). There the joint path is a least-squares cubic spline instead, by
the tool's path length (metres travelled plus 0.1 m per radian turned), with as few
evenly spaced knots as keep every frame's tool pose within ``knot_tolerance_share`` of
the task's tolerance of its target (checked by forward kinematics at each frame).
`toppra` finds the fastest parametrisation under two kinds of limits per joint,
chosen so that any solution lies inside the actuator's torque-speed envelope:
speed ≤ α·(no-load speed) and |torque| ≤ envelope(α·no-load speed), for the α (of
`TimingOptions.speed_shares`) that gives the shortest motion, with a joint
acceleration limit (`TimingOptions`). Every sample then keeps those limits (the
motion is slowed uniformly if one between TOPP-RA's grid points would not). A top
tool speed (``max_tcp_speed_m_s``) is an exact speed limit along the path; a top tool
acceleration is met by slowing the whole motion uniformly; a ``duration_s`` longer
than the fastest motion stretches it uniformly. Frames with ``t`` are timed by the
user: the spline then runs through them at their times. The result is sampled on an
even grid, with Pinocchio's inverse dynamics (RNEA, payload included) at every sample.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import toppra
import toppra.algorithm
import toppra.constraint
from numpy.typing import NDArray
from scipy.interpolate import CubicHermiteSpline, CubicSpline, make_lsq_spline

from core.budget import Budget, check
from core.kinematics.arm import load_torques_nm
from core.model.parts import ActuatorSpec
from core.model.targets import ToolLoad
from core.model.transforms import AXES, orientation_error_rad
from core.motion.results import TimedTrajectory

Array = NDArray[np.float64]
MAX_SLOWDOWNS = 4  # rounds of uniform slow-down after TOPP-RA (each resamples the motion)

OnTool = tuple[int, ToolLoad] | None  # (the tool point's frame, the load on it)
STILL_RAD = 1e-6  # a joint path whose joints all move less than this holds still (rad)


@dataclass(frozen=True, slots=True)
class TimingOptions:
    """Settings of the timing.

    ``grid_per_segment``: TOPP-RA grid points between two frames (at least
    ``min_grid`` and at most ``max_grid`` in all); ``sample_dt_s``: the output grid's
    step (s), shortened so a trajectory has at least ``min_samples``; ``speed_shares``:
    the shares α of the no-load speed tried (see the module).
    ``max_joint_acceleration_rad_s2``: a limit on every joint's acceleration (None: the
    torques alone limit it). HEBI's Arm API leaves it unlimited by default, but its
    actuators' rotor inertia (which the catalog does not carry) bounds a light joint's
    acceleration in reality; without it a wrist with a light tool would be timed at
    thousands of rad/s², so armsynth limits it by default.
    """

    grid_per_segment: int = 4
    min_grid: int = 100
    max_grid: int = 600
    sample_dt_s: float = 0.01
    min_samples: int = 200
    speed_shares: tuple[float, ...] = (0.3, 0.45, 0.6, 0.75)
    exact_knots: int = 64
    knot_tolerance_share: float = 0.5
    max_joint_acceleration_rad_s2: float | None = 20.0
    torque_share: float = 0.9


@dataclass(frozen=True, slots=True)
class TimingRequest:
    """What one trajectory asks of its timing (see `core.model.task.TrajectoryIn`)."""

    name: str
    times_s: Array | None = None
    duration_s: float | None = None
    max_tcp_speed_m_s: float | None = None
    max_tcp_acceleration_m_s2: float | None = None
    # the frames (n, 4, 4) and the task's tolerance (m, rad, free axis): a dense path's
    # spline may leave out frames only while it passes every one within tolerance
    targets_in_world: Array | None = None
    tolerance: tuple[float, float, str | None] | None = None
    load: ToolLoad | None = None  # the process's load on the tool all along


class _Path:
    """The C2 joint path: one spline, which TOPP-RA times and the samples are taken from,
    and ``ss``, each frame's place along it. By default through the frames' joint values,
    by joint-space chord length."""

    def __init__(self, waypoints: Array, ss: Array | None = None, spline: Any = None) -> None:
        if ss is None:
            steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
            ss = np.concatenate([[0.0], np.cumsum(np.maximum(steps, 1e-9))])
        self.ss = ss
        self.spline = spline or toppra.SplineInterpolator(ss, waypoints, bc_type="not-a-knot")

    @staticmethod
    def fitted(waypoints: Array, ss: Array, knots: int) -> _Path:
        """A least-squares cubic spline of the joint values by ``ss``, ``knots`` interior
        knots evenly spaced (resampled densely for TOPP-RA's interpolator)."""
        interior = np.linspace(ss[0], ss[-1], knots + 2)[1:-1]
        t = np.concatenate([[ss[0]] * 4, interior, [ss[-1]] * 4])
        fit = make_lsq_spline(ss, waypoints, t, k=3)
        dense = np.linspace(ss[0], ss[-1], 8 * (knots + 1) + 1)
        return _Path(waypoints, ss, toppra.SplineInterpolator(dense, fit(dense)))

    def grid(self, per_segment: int, least: int, most: int) -> tuple[Array, Array]:
        """TOPP-RA grid points containing every frame, and the frames' grid indices."""
        segments = max(1, len(self.ss) - 1)
        per = max(per_segment, math.ceil(least / segments))
        per = max(1, min(per, (most - 1) // segments))
        grid = [self.ss[0]]
        frames = [0]
        for a, b in zip(self.ss[:-1], self.ss[1:], strict=True):
            grid.extend(a + (b - a) * k / per for k in range(1, per + 1))
            frames.append(len(grid) - 1)
        return np.array(grid), np.array(frames)


def _smooth_path(
    model: pin.Model,
    data: pin.Data,
    tcp_frame: int,
    waypoints: Array,
    request: TimingRequest,
    options: TimingOptions,
) -> _Path:
    """The path through every frame, or on a dense path a least-squares fit with as
    few knots as keep each frame within tolerance (see the module)."""
    n = len(waypoints)
    targets = request.targets_in_world
    if n <= options.exact_knots or targets is None or request.tolerance is None:
        return _Path(waypoints)
    tol_p, tol_o, free = request.tolerance
    axis = AXES[free] if free else None
    share = options.knot_tolerance_share
    travelled = np.linalg.norm(np.diff(targets[:, :3, 3], axis=0), axis=1)
    turned = np.array([orientation_error_rad(a, b, None) for a, b in itertools.pairwise(targets)])
    ss = np.concatenate([[0.0], np.cumsum(np.maximum(travelled + 0.1 * turned, 1e-9))])
    knots = 8
    while knots + 4 <= n:
        path = _Path.fitted(waypoints, ss, knots)
        if all(
            _within(
                model, data, tcp_frame, path.spline(s), target, share * tol_p, share * tol_o, axis
            )
            for s, target in zip(ss, targets, strict=True)
        ):
            return path
        knots *= 2
    return _Path(waypoints)


def _within(
    model: pin.Model,
    data: pin.Data,
    tcp_frame: int,
    q: Array,
    target: Array,
    tol_p: float,
    tol_o: float,
    axis: int | None,
) -> bool:
    pin.framesForwardKinematics(model, data, q)
    tool = data.oMf[tcp_frame]
    if float(np.linalg.norm(tool.translation - target[:3, 3])) > tol_p:
        return False
    return orientation_error_rad(tool.rotation, target, axis) <= tol_o


def _inverse_dynamics(
    model: pin.Model, data: pin.Data, on_tool: OnTool
) -> Callable[[Array, Array, Array], Array]:
    def rnea(q: Array, qd: Array, qdd: Array) -> Array:
        tau = np.array(pin.rnea(model, data, q, qd, qdd))
        if on_tool is not None:
            tau += load_torques_nm(model, data, on_tool[0], q, on_tool[1])
        return tau

    return rnea


def _tcp_speed_limits(
    model: pin.Model, data: pin.Data, tcp_frame: int, path: _Path, speed_m_s: float, cap: Array
) -> Callable[[float], Array]:
    """Joint speed limits at s that hold the tool point's speed to ``speed_m_s``."""

    def limits(s: float) -> Array:
        q = path.spline(s)
        dq = path.spline(s, 1)
        jac = pin.computeFrameJacobian(model, data, q, tcp_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        tool_rate = float(np.linalg.norm(jac @ dq))  # m per unit of s
        top = cap.copy()
        if tool_rate > 1e-12:
            moving = np.abs(dq) > 1e-9
            top[moving] = np.minimum(cap[moving], np.abs(dq[moving]) * speed_m_s / tool_rate)
        return np.stack([-top, top], axis=1)

    return limits


def _parametrise(
    path: _Path, grid: Array, frames: Array, sd: Array, options: TimingOptions
) -> tuple[Array, Array, Array, Array, Array]:
    """Sample TOPP-RA's parametrisation (ṡ at the grid points, constant s̈ between them)
    evenly in time: t, q, qd, qdd, and the frames' times."""
    ds = np.diff(grid)
    seg_dt = 2 * ds / np.maximum(sd[:-1] + sd[1:], 1e-12)
    t_grid = np.concatenate([[0.0], np.cumsum(seg_dt)])
    accel = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * ds)
    duration = float(t_grid[-1])
    t = np.arange(0.0, duration, _step(duration, options))
    t = np.append(t, duration) if len(t) == 0 or t[-1] < duration - 1e-12 else t
    seg = np.clip(np.searchsorted(t_grid, t, side="right") - 1, 0, len(ds) - 1)
    tau = t - t_grid[seg]
    s = np.clip(grid[seg] + sd[seg] * tau + 0.5 * accel[seg] * tau**2, grid[0], grid[-1])
    s_dot = np.maximum(sd[seg] + accel[seg] * tau, 0.0)
    s_ddot = accel[seg]
    q = path.spline(s)
    dq = path.spline(s, 1)
    ddq = path.spline(s, 2)
    qd = dq * s_dot[:, None]
    qdd = ddq * (s_dot**2)[:, None] + dq * s_ddot[:, None]
    return t, q, qd, qdd, t_grid[frames]


def _overshoot(
    model: pin.Model,
    data: pin.Data,
    actuators: Sequence[ActuatorSpec],
    q: Array,
    qd: Array,
    qdd: Array,
    options: TimingOptions,
    on_tool: OnTool = None,
) -> float:
    """How much slower the sampled motion must run so that every sample, not only
    TOPP-RA's grid points, keeps its speed, acceleration and envelope limits (≥ 1)."""
    ratio = 1.0
    if options.max_joint_acceleration_rad_s2 is not None:
        ratio = max(ratio, float(np.abs(qdd).max()) / options.max_joint_acceleration_rad_s2)
    tau = _torques(model, data, q, qd, qdd, on_tool)
    gravity = _torques(model, data, q, np.zeros_like(qd), np.zeros_like(qdd), on_tool)
    for k, actuator in enumerate(actuators):
        available = actuator.available_torque_nm(qd[:, k])
        spare = available - np.abs(gravity[:, k])  # what the motion's own torque may use
        moving = np.abs(tau[:, k] - gravity[:, k])
        over = moving > np.maximum(spare, 0.0) + 1e-12
        if over.any() and np.all(spare[over] > 0):
            ratio = max(ratio, float(np.max(moving[over] / spare[over])))
    return math.sqrt(ratio) * (1 + 1e-6) if ratio > 1.0 else 1.0


def _step(duration_s: float, options: TimingOptions) -> float:
    """The output grid's step for a motion of ``duration_s``."""
    return min(options.sample_dt_s, max(duration_s, 1e-6) / options.min_samples)


def _stretch(
    t: Array, qd: Array, qdd: Array, frame_times: Array, factor: float
) -> tuple[Array, Array, Array, Array]:
    """The same motion ``factor`` (≥ 1) times slower."""
    return t * factor, qd / factor, qdd / factor**2, frame_times * factor


def _tcp_speed(model: pin.Model, data: pin.Data, tcp_frame: int, q: Array, qd: Array) -> float:
    """The largest tool-point speed (m/s) of a sampled motion."""
    top = 0.0
    for qi, qdi in zip(q, qd, strict=True):
        jac = pin.computeFrameJacobian(model, data, qi, tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        top = max(top, float(np.linalg.norm(jac[:3] @ qdi)))
    return top


def _tcp_acceleration(
    model: pin.Model, data: pin.Data, tcp_frame: int, t: Array, q: Array
) -> float:
    """The largest tool-point acceleration (m/s²) of a sampled motion (second differences)."""
    if len(t) < 3:
        return 0.0
    points = []
    for qi in q:
        pin.framesForwardKinematics(model, data, qi)
        points.append(np.array(data.oMf[tcp_frame].translation))
    p = np.array(points)
    dt = np.diff(t)
    v = np.diff(p, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / ((dt[1:] + dt[:-1]) / 2)[:, None]
    return float(np.linalg.norm(a, axis=1).max())


_AT_BOTH_ENDS = toppra.constraint.DiscretizationType.Interpolation  # of each grid segment


@functools.lru_cache(maxsize=256)
def _joint_box(kind: str, upper: tuple[float, ...]) -> toppra.constraint.LinearConstraint:
    """TOPP-RA's joint ``kind`` ("velocity" or "acceleration") limits, ±``upper`` (rad/s
    or rad/s²), held at both ends of each grid segment: made once per limits, since its
    constructor formats every joint's limits into a string (about 0.1 ms a joint; a
    timed cycle makes dozens), and its constraint parameters depend on the path alone."""
    limits = np.stack([-np.array(upper), np.array(upper)], axis=1)
    if kind == "velocity":
        made = toppra.constraint.JointVelocityConstraint(limits)
    else:
        made = toppra.constraint.JointAccelerationConstraint(limits)
    made.set_discretization_type(_AT_BOTH_ENDS)
    return made


def time_trajectory(
    model: pin.Model,
    tcp_frame: int,
    actuators: Sequence[ActuatorSpec],
    waypoints_rad: Array,
    request: TimingRequest,
    options: TimingOptions | None = None,
    budget: Budget | None = None,
) -> TimedTrajectory:
    """Time one trajectory's joint path (see the module). ``model`` carries the payload;
    ``actuators[k]`` rates joint k. Always returns a motion: whether it fits the
    envelope, the duration or the cycle is for `core.motion.dynamics` to judge. ``budget`` is
    checked before each TOPP-RA pass and each slow-down (`core.budget`)."""
    options = options or TimingOptions()
    data = model.createData()
    on_tool = None if request.load is None else (tcp_frame, request.load)
    waypoints = np.asarray(waypoints_rad, dtype=np.float64).reshape(len(waypoints_rad), -1)
    nq = waypoints.shape[1]
    if len(waypoints) < 2 or nq == 0 or float(np.ptp(waypoints, axis=0).max()) <= STILL_RAD:
        return _hold(model, data, request.name, waypoints, on_tool)  # (a path that does not move)
    if request.times_s is not None:
        return _user_timed(model, data, request.name, waypoints, request.times_s, options, on_tool)
    path = _smooth_path(model, data, tcp_frame, waypoints, request, options)
    grid, frames = path.grid(options.grid_per_segment, options.min_grid, options.max_grid)
    no_load = np.array([a.max_speed_rad_s for a in actuators])
    rnea = _inverse_dynamics(model, data, on_tool)
    best: tuple[float, Array] | None = None
    for share in options.speed_shares:
        check(budget)
        cap = share * no_load
        torque = np.array(
            [float(a.available_torque_nm(share * a.max_speed_rad_s)) for a in actuators]
        )
        if request.max_tcp_speed_m_s is not None:
            speed = toppra.constraint.JointVelocityConstraintVarying(
                _tcp_speed_limits(model, data, tcp_frame, path, request.max_tcp_speed_m_s, cap)
            )
        else:
            speed = _joint_box("velocity", tuple(cap.tolist()))
        effort = toppra.constraint.JointTorqueConstraint(
            rnea, np.stack([-torque, torque], axis=1), np.zeros(nq)
        )
        effort.set_discretization_type(_AT_BOTH_ENDS)
        speed.set_discretization_type(_AT_BOTH_ENDS)
        constraints = [speed, effort]
        if options.max_joint_acceleration_rad_s2 is not None:
            top = (options.max_joint_acceleration_rad_s2,) * nq
            constraints.append(_joint_box("acceleration", top))
        instance = toppra.algorithm.TOPPRA(constraints, path.spline, gridpoints=grid)
        _, sd, _, _ = instance.compute_parameterization(0.0, 0.0, return_data=True)
        if sd is None or np.isnan(sd).any():
            continue
        sd = np.maximum(np.asarray(sd, dtype=np.float64), 0.0)
        duration = float(np.sum(2 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-12)))
        if best is None or duration < best[0]:
            best = (duration, sd)
    if best is None:  # no share keeps the path within the envelope: crawl, and say so later
        sd = np.full(len(grid), 1e-3)
        sd[0] = sd[-1] = 0.0
    else:
        sd = best[1]
    t, q, qd, qdd, frame_times = _parametrise(path, grid, frames, sd, options)
    for _ in range(MAX_SLOWDOWNS):  # each slow-down resamples: check the new samples too
        check(budget)
        factor: float = _overshoot(model, data, actuators, q, qd, qdd, options, on_tool)
        if request.max_tcp_speed_m_s is not None:  # exact at the grid points only
            top_speed = _tcp_speed(model, data, tcp_frame, q, qd)
            factor = max(factor, top_speed / request.max_tcp_speed_m_s * (1 + 1e-6))
        if request.max_tcp_acceleration_m_s2 is not None:
            fastest = _tcp_acceleration(model, data, tcp_frame, t, q)
            factor = max(factor, math.sqrt(fastest / request.max_tcp_acceleration_m_s2))
        if request.duration_s is not None and t[-1] < request.duration_s:
            factor = max(factor, request.duration_s / float(t[-1]))
        if factor <= 1.0:
            break
        t, qd, qdd, frame_times = _stretch(t, qd, qdd, frame_times, factor)
        t, q, qd, qdd = _resample(t, q, qd, qdd, _step(float(t[-1]), options))
    tau = _torques(model, data, q, qd, qdd, on_tool)
    return TimedTrajectory(request.name, t, q, qd, qdd, tau, frame_times, request.load)


def slowed(
    model: pin.Model, motion: TimedTrajectory, factor: float, options: TimingOptions
) -> TimedTrajectory:
    """The same path ``factor`` (≥ 1) times slower, torques recomputed (RNEA)."""
    if factor <= 1.0 or len(motion.t_s) < 2:
        return motion
    t, qd, qdd, frame_times = _stretch(
        motion.t_s, motion.qd_rad_s, motion.qdd_rad_s2, motion.frame_times_s, factor
    )
    t, q, qd, qdd = _resample(t, motion.q_rad, qd, qdd, _step(float(t[-1]), options))
    tau = _torques(model, model.createData(), q, qd, qdd, _on_tool(model, motion.load))
    return TimedTrajectory(motion.name, t, q, qd, qdd, tau, frame_times, motion.load)


def _resample(
    t: Array, q: Array, qd: Array, qdd: Array, dt_s: float
) -> tuple[Array, Array, Array, Array]:
    """A stretched motion back on an even grid of ``dt_s`` (cubic Hermite in q)."""
    even = np.arange(0.0, t[-1], dt_s)
    even = np.append(even, t[-1]) if even[-1] < t[-1] - 1e-12 else even
    spline = CubicHermiteSpline(t, q, qd, axis=0)
    accel = np.stack([np.interp(even, t, qdd[:, k]) for k in range(q.shape[1])], axis=1)
    return even, spline(even), spline(even, 1), accel


def _torques(
    model: pin.Model, data: pin.Data, q: Array, qd: Array, qdd: Array, on_tool: OnTool = None
) -> Array:
    tau = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(len(q))])
    if on_tool is not None and len(q) and q.shape[1]:
        frame, load = on_tool
        tau += np.array([load_torques_nm(model, data, frame, qi, load) for qi in q])
    return tau


def _on_tool(model: pin.Model, load: ToolLoad | None) -> OnTool:
    """The load on the model's tool point (its ``tcp`` frame), if any."""
    return None if load is None else (model.getFrameId("tcp"), load)


def held(
    model: pin.Model,
    name: str,
    q_rad: Array,
    duration_s: float,
    load: ToolLoad | None,
    options: TimingOptions | None = None,
) -> TimedTrajectory:
    """The arm held still at ``q_rad`` for ``duration_s`` (a dwell), sampled on the
    timing's grid, its torques those of gravity, the payload and ``load``."""
    options = options or TimingOptions()
    step = _step(duration_s, options)
    t = np.arange(0.0, duration_s, step)
    t = np.append(t, duration_s) if len(t) == 0 or t[-1] < duration_s - 1e-12 else t
    q = np.repeat(np.asarray(q_rad, dtype=np.float64)[None], len(t), axis=0)
    zero = np.zeros_like(q)
    tau = _torques(model, model.createData(), q, zero, zero, _on_tool(model, load))
    return TimedTrajectory(name, t, q, zero, zero, tau, np.zeros(0), load)


def _hold(
    model: pin.Model, data: pin.Data, name: str, waypoints: Array, on_tool: OnTool
) -> TimedTrajectory:
    """A one-frame trajectory: the arm holds still there (t = 0 only)."""
    q = waypoints[:1]
    zero = np.zeros_like(q)
    tau = _torques(model, data, q, zero, zero, on_tool) if q.shape[1] else zero
    load = on_tool[1] if on_tool else None
    return TimedTrajectory(name, np.zeros(1), q, zero, zero, tau, np.zeros(len(waypoints)), load)


def _user_timed(
    model: pin.Model,
    data: pin.Data,
    name: str,
    waypoints: Array,
    times_s: Array,
    options: TimingOptions,
    on_tool: OnTool,
) -> TimedTrajectory:
    """The spline through the frames at the user's times (t from 0), at rest at both ends."""
    times = np.asarray(times_s, dtype=np.float64) - float(times_s[0])
    spline = CubicSpline(times, waypoints, bc_type="clamped", axis=0)
    t = np.arange(0.0, times[-1], _step(float(times[-1]), options))
    t = np.append(t, times[-1]) if t[-1] < times[-1] - 1e-12 else t
    q, qd, qdd = spline(t), spline(t, 1), spline(t, 2)
    tau = _torques(model, data, q, qd, qdd, on_tool)
    return TimedTrajectory(name, t, q, qd, qdd, tau, times, on_tool[1] if on_tool else None)
