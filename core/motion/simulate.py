"""A simulated run of a timed motion in MuJoCo, with a controller like HEBI's.

The package's MJCF (`core.motion.mjcf`) is simulated with gravity and the payload on,
along the whole cycle: its trajectories, transitions and dwells one after another, from
rest at the first sample, the process's loads pushing on the tool where the task gives
them. Each joint's command is HEBI's
scheme: the feed-forward torque of the timed motion (inverse dynamics) plus position
and velocity feedback, limited by the actuator's torque-speed envelope at the joint's
current speed. Feedback gains come from each joint's inertia at the start
(``kp = m·ω²``, ``kd = 2ζ·m·ω``, ``m = 1 / (M⁻¹)ⱼⱼ``: the inertia a joint moves with the
others free, which keeps the explicit feedback stable), so light wrists and heavy
shoulders respond alike. At every task frame's time the ``tcp`` site is compared
with the frame: the largest and RMS position and orientation errors, and whether they
stay within the task's tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicHermiteSpline

from core.budget import Budget, check
from core.model.parts import ActuatorSpec
from core.model.targets import Targets, ToolLoad
from core.model.transforms import AXES, orientation_error_rad
from core.motion.results import SimulationResult, TimedTrajectory

Array = NDArray[np.float64]
BUDGET_STEPS = 200  # simulation steps between two budget checks (a few ms)


@dataclass(frozen=True, slots=True)
class SimulationOptions:
    """``timestep_s``: MuJoCo's step (s), lengthened up to ``max_timestep_s`` so that a
    long motion takes at most ``max_steps``; ``bandwidth_hz`` and ``damping_ratio``: the
    feedback's natural frequency and damping (see the module)."""

    timestep_s: float = 0.002
    max_timestep_s: float = 0.005
    max_steps: int = 2000
    bandwidth_hz: float = 8.0
    damping_ratio: float = 1.0


def feedback_gains(
    mass_matrix: Array, options: SimulationOptions | None = None
) -> tuple[Array, Array]:
    """The position feedback's gains (kp N·m/rad, kd N·m·s/rad per joint) for the arm
    with joint-space inertia ``mass_matrix`` (kg·m²): ``kp = m·ω²``, ``kd = 2ζ·m·ω`` with
    ``m = 1 / (M⁻¹)ⱼⱼ``, the inertia each joint moves with the others free."""
    options = options or SimulationOptions()
    omega = 2 * math.pi * options.bandwidth_hz
    m = 1.0 / np.diag(np.linalg.inv(mass_matrix))
    return m * omega**2, 2 * options.damping_ratio * m * omega


def envelope_of(actuators: Sequence[ActuatorSpec]) -> Callable[[Array], Array]:
    """A function of joint speeds (rad/s, one per joint) giving each joint's available
    torque (N·m): vectorised for the straight-line envelopes."""
    if any(a.torque_speed_nm for a in actuators):
        return lambda speeds: np.array(
            [float(a.available_torque_nm(v)) for a, v in zip(actuators, speeds, strict=True)]
        )
    peak = np.array([a.peak_torque_nm for a in actuators])
    no_load = np.array([a.max_speed_rad_s for a in actuators])
    return lambda speeds: peak * np.maximum(1.0 - np.abs(speeds) / no_load, 0.0)


def _push(model: mujoco.MjModel, data: mujoco.MjData, site: int, body: int, load: ToolLoad) -> None:
    """The load on the tool at the tcp site, as generalised forces (``qfrc_applied``)."""
    rotation = data.site_xmat[site].reshape(3, 3)
    force, torque = np.array(load.force_n), np.array(load.torque_nm)
    if not load.in_world:
        force, torque = rotation @ force, rotation @ torque
    data.qfrc_applied[:] = 0.0
    point = data.site_xpos[site].copy()
    mujoco.mj_applyFT(model, data, force, torque, point, body, data.qfrc_applied)


def simulate(
    mjcf_xml: str,
    motions: Sequence[TimedTrajectory],
    targets: Sequence[Targets | None],
    actuators: Sequence[ActuatorSpec],
    tolerance: tuple[float, float, str | None],
    options: SimulationOptions | None = None,
    budget: Budget | None = None,
    continuous: bool = True,
) -> SimulationResult:
    """Simulate the timed motions one after another and measure the tcp against the
    frames of each that has ``targets`` (None: a transition or a dwell, not measured).

    ``continuous``: each motion starts where the last one ended (a cycle), the
    simulated state carried over; else each starts afresh at its first sample. A motion
    with a ``load`` has it pushing on the tool all along (and its feed-forward holds it).
    ``tolerance``: (position m, orientation rad, free axis or None) of the task.
    ``budget`` is checked every `BUDGET_STEPS` steps (`core.budget`).
    """
    options = options or SimulationOptions()
    longest = max((m.duration_s for m in motions), default=0.0)
    step_s = min(options.max_timestep_s, max(options.timestep_s, longest / options.max_steps))
    model = mujoco.MjModel.from_xml_string(mjcf_xml)
    model.opt.timestep = step_s
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    axis = AXES.get(tolerance[2] or "")
    envelope = envelope_of(actuators)
    position_errors: list[float] = []
    orientation_errors: list[float] = []
    worst = ("", 0, -1.0)
    simulated = 0.0
    per_frame: list[tuple[str, float, float]] = []
    tool_body = int(model.site_bodyid[site])
    for number, (motion, target) in enumerate(zip(motions, targets, strict=True)):
        if number == 0 or not continuous:
            mujoco.mj_resetData(model, data)
            data.qpos[:] = motion.q_rad[0]
            mujoco.mj_forward(model, data)
        inertia = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, inertia)
        kp, kd = feedback_gains(inertia, options)
        duration = motion.duration_s
        frame_times = motion.frame_times_s if target is not None else np.zeros(0)
        steps = math.ceil(duration / step_s - 1e-9)
        t_sim = np.arange(steps + 1) * step_s
        if len(motion.t_s) > 1:
            reference = CubicHermiteSpline(motion.t_s, motion.q_rad, motion.qd_rad_s, axis=0)
            q_ref, qd_ref = reference(t_sim), reference(t_sim, 1)
        else:
            q_ref = motion.q_rad[:1].repeat(len(t_sim), 0)
            qd_ref = np.zeros((len(t_sim), model.nv))
        ff = np.stack(
            [np.interp(t_sim, motion.t_s, motion.tau_nm[:, j]) for j in range(model.nv)], axis=1
        )
        # the command's terms that do not depend on the state: ff + kp·q_ref + kd·qd_ref
        planned = ff + kp * q_ref + kd * qd_ref
        # the tcp at each frame's exact time, interpolated between the steps around it (the
        # tcp is read only at the steps either side of a frame's time)
        times = frame_times.tolist()
        before_p, before_r = data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()
        pending = 0
        for step in range(steps + 1):
            now = step * step_s
            if pending < len(times) and times[pending] <= now + 1e-12:
                after_p = data.site_xpos[site].copy()
                after_r = data.site_xmat[site].reshape(3, 3).copy()
            while pending < len(times) and times[pending] <= now + 1e-12:
                u = 1.0 - (now - times[pending]) / step_s if step else 1.0
                position = before_p + min(max(u, 0.0), 1.0) * (after_p - before_p)
                rotation = after_r if u >= 0.5 else before_r
                assert target is not None
                frame = target.tool_in_world[pending]
                p_err = float(np.linalg.norm(position - frame[:3, 3]))
                o_err = orientation_error_rad(rotation, frame, axis)
                position_errors.append(p_err)
                orientation_errors.append(o_err)
                per_frame.append((motion.name, times[pending], p_err))
                if p_err / tolerance[0] > worst[2]:
                    worst = (motion.name, pending, p_err / tolerance[0])
                pending += 1
            if step == steps:
                break
            if step % BUDGET_STEPS == 0:
                check(budget)
            if pending < len(times) and times[pending] <= now + step_s + 1e-12:
                before_p = data.site_xpos[site].copy()  # a frame falls before the next step
                before_r = data.site_xmat[site].reshape(3, 3).copy()
            command = planned[step] - kp * data.qpos - kd * data.qvel
            limit = envelope(data.qvel)
            data.ctrl[:] = np.minimum(np.maximum(command, -limit), limit)
            if motion.load is not None:  # the process pushes on the tool
                _push(model, data, site, tool_body, motion.load)
            mujoco.mj_step(model, data)
            mujoco.mj_kinematics(model, data)  # the sites at the new state, not the old one
        simulated += steps * step_s
        data.qfrc_applied[:] = 0.0
    p = np.array(position_errors) if position_errors else np.zeros(1)
    o = np.array(orientation_errors) if orientation_errors else np.zeros(1)
    return SimulationResult(
        max_position_error_m=float(p.max()),
        rms_position_error_m=float(np.sqrt(np.mean(p**2))),
        max_orientation_error_rad=float(o.max()),
        rms_orientation_error_rad=float(np.sqrt(np.mean(o**2))),
        worst_trajectory=worst[0],
        worst_frame=worst[1],
        within_tolerance=bool(p.max() <= tolerance[0] and o.max() <= tolerance[1]),
        simulated_s=simulated,
        frame_errors_m=tuple(per_frame),
    )
