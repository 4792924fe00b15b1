"""Timing, torques along the motion and the simulated run (real Pinocchio, toppra, MuJoCo)."""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from core.evaluation.solve import evaluate
from core.kinematics.arm import ArmContext, build_arm
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.objective import part_cost
from core.model.reasons import ReasonCode
from core.model.task import parse_task
from core.model.transforms import rot_x
from core.motion.timing import TimingOptions, TimingRequest, time_trajectory
from core.search import SearchOptions, search
from core.search.acceptance import Stage, accept_complete
from tests.helpers import ROOT, fk_frames, kit, smooth_motion, task_json

ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())


def _example(name: str) -> dict[str, Any]:
    return dict(json.loads((ROOT / "examples" / f"{name}.json").read_text()))


def test_rnea_of_a_pendulum_is_mgl_cos_q_plus_i_qdd(tiny: Catalog) -> None:
    """One joint on a horizontal axis: the timed motion's torques equal m·g·l·cos q + I·q̈,
    with m, l and I summed here from the parts' catalog figures."""
    design = Design.of(["tbase", "J1", "rod-200", "tip"])
    parts = design.parts(tiny)
    base = np.eye(4)
    base[:3, :3] = rot_x(math.pi / 2)  # the joint axis along -y: gravity swings it
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext(base_in_world=base))
    # the body after the joint: the rod at the joint frame, the tip at the rod's output
    joint = parts[1].actuator
    assert joint is not None and parts[2].output is not None
    rod_in_joint = parts[1].output_in_part()
    rod_in_joint = np.linalg.inv(joint.joint_pose.matrix()) @ rod_in_joint.matrix()
    tip_in_joint = rod_in_joint @ parts[2].output.pose.matrix()
    mass, first, inertia_z = 0.0, np.zeros(3), 0.0
    for part, frame in ((parts[2], rod_in_joint), (parts[3], tip_in_joint)):
        com = frame[:3, :3] @ np.array(part.inertial.com_m) + frame[:3, 3]
        ixx, iyy, izz, ixy, ixz, iyz = part.inertial.inertia_kgm2
        tensor = frame[:3, :3] @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        tensor = tensor @ frame[:3, :3].T
        mass += part.inertial.mass_kg
        first += part.inertial.mass_kg * com
        inertia_z += tensor[2, 2] + part.inertial.mass_kg * (com[0] ** 2 + com[1] ** 2)
    c = first / mass
    path = np.linspace(-1.0, 1.0, 9)[:, None]
    motion = time_trajectory(arm.model, arm.tcp_frame, [joint], path, TimingRequest("swing"))
    q, qdd = motion.q_rad[:, 0], motion.qdd_rad_s2[:, 0]
    expected = mass * 9.81 * (c[0] * np.cos(q) - c[1] * np.sin(q)) + inertia_z * qdd
    np.testing.assert_allclose(motion.tau_nm[:, 0], expected, atol=1e-9)


def test_the_timing_keeps_every_joint_within_its_limits(hebi: Catalog) -> None:
    """Kit A-2085-05 on a smooth 20-frame motion: at every sample each joint's speed is
    below its no-load speed, its torque within the envelope at that speed, and its
    acceleration within the timing's limit."""
    design = kit("A-2085-05", hebi)
    parts = design.parts(hebi)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext(), with_geometry=False)
    actuators = [a for p in parts if (a := p.actuator) is not None]
    rng = np.random.default_rng(3)
    qs = np.array(smooth_motion(rng.uniform(-1, 1, 5), rng.uniform(-0.5, 0.5, 5), 20))
    options = TimingOptions()
    motion = time_trajectory(arm.model, arm.tcp_frame, actuators, qs, TimingRequest("m"))
    for k, actuator in enumerate(actuators):
        speed = np.abs(motion.qd_rad_s[:, k])
        assert speed.max() < actuator.max_speed_rad_s
        available = actuator.available_torque_nm(speed)
        assert np.all(np.abs(motion.tau_nm[:, k]) <= available * (1 + 1e-3))
        assert options.max_joint_acceleration_rad_s2 is not None
        assert np.abs(motion.qdd_rad_s2[:, k]).max() <= options.max_joint_acceleration_rad_s2 * 1.02
    np.testing.assert_allclose(motion.q_rad[[0, -1]], qs[[0, -1]], atol=1e-9)


def test_the_timing_is_no_slower_than_bang_bang_on_a_straight_path(hebi: Catalog) -> None:
    """One vertical joint turning 2 rad: the timed motion takes no longer than the
    bang-bang motion under the same speed caps, torque and acceleration limits."""
    design = Design.of(["base-plate", "X5-4", "welding-torch"])
    parts = design.parts(hebi)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext(), with_geometry=False)
    actuator = parts[1].actuator
    assert actuator is not None
    options = TimingOptions()
    path = np.linspace(0.0, 2.0, 5)[:, None]
    motion = time_trajectory(arm.model, arm.tcp_frame, [actuator], path, TimingRequest("turn"))
    inertia = float(pin.crba(arm.model, arm.data, np.zeros(1))[0, 0])
    best = math.inf
    for share in options.speed_shares:
        v = share * actuator.max_speed_rad_s
        torque = options.torque_share * float(actuator.available_torque_nm(v))
        a = min(torque / inertia, options.max_joint_acceleration_rad_s2 or math.inf)
        distance = 2.0
        bang = distance / v + v / a if distance >= v * v / a else 2 * math.sqrt(distance / a)
        best = min(best, bang)
    assert motion.duration_s <= best * 1.01


def _kit_task(hebi: Catalog, **extra: Any) -> tuple[Design, Any]:
    design = kit("A-2085-03", hebi)
    rng = np.random.default_rng(3)
    qs = smooth_motion(rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3), 12)
    data = task_json("gripper", fk_frames(design, hebi, qs))
    data["trajectories"][0].update(extra.pop("trajectory", {}))
    data.update(extra)
    return design, prepare(parse_task(data), hebi)


def test_a_short_duration_fails_naming_the_joint_and_the_time_needed(hebi: Catalog) -> None:
    """Kit A-2085-03 passes its motion untimed, but not in 0.1 s: the reason is too_slow,
    names the limiting joint and the least time the motion takes."""
    design, free = _kit_task(hebi)
    assert evaluate(design, free).ok
    fastest = evaluate(design, free).motion.cycle_time_s
    _, short = _kit_task(hebi, trajectory={"duration_s": 0.1})
    ev = evaluate(design, short)
    assert [r.code for r in ev.reasons] == [ReasonCode.TOO_SLOW]
    reason = ev.reasons[0]
    assert reason.joint is not None and f"joint_{reason.joint}" in reason.message
    assert f"at least {fastest:.2f} s, the task allows 0.1 s" in reason.message


def test_a_long_duration_is_met_exactly(hebi: Catalog) -> None:
    """duration_s longer than the fastest motion: the motion takes exactly that long."""
    design, prepared = _kit_task(hebi, trajectory={"duration_s": 5.0})
    ev = evaluate(design, prepared)
    assert ev.ok and ev.motion.cycle_time_s == pytest.approx(5.0, abs=1e-9)


@pytest.mark.slow
def test_a_cycle_time_no_design_meets_says_the_best_found(hebi: Catalog) -> None:
    """cycle_time_s of 0.05 s: no design; the message gives the closest design's cycle
    time and the joint that limits it."""
    task = copy.deepcopy(ARC)
    task["cycle_time_s"] = 0.05
    result = search(parse_task(task), hebi, SearchOptions(time_limit_s=10))
    assert result.design is None
    assert result.evaluation is not None and result.evaluation.motion is not None
    cycle = result.evaluation.motion.cycle_time_s
    too_slow = [r for r in result.evaluation.reasons if r.code == ReasonCode.TOO_SLOW]
    assert too_slow and f"the cycle takes at least {cycle:.2f} s" in too_slow[0].message
    assert "joint_1" in too_slow[0].message


def test_the_search_takes_a_stronger_variant_for_a_short_duration(hebi: Catalog) -> None:
    """The arc with 6 kg held 0.5 m out: untimed, an X5-1 turns it (slowly); in 3 s only
    an X5-4 can, and the search picks it."""
    task = copy.deepcopy(ARC)
    task["payload"] = {"mass": 6.0, "com": [0.5, 0.0, 0.0]}
    free = search(parse_task(task), hebi, SearchOptions(time_limit_s=20))
    task["trajectories"][0]["duration_s"] = 3.0
    timed = search(parse_task(task), hebi, SearchOptions(time_limit_s=20))
    assert free.design == Design.of(["base-plate", "X5-1", "welding-torch"])
    assert timed.design == Design.of(["base-plate", "X5-4", "welding-torch"])
    assert timed.evaluation is not None and timed.evaluation.motion.cycle_time_s == pytest.approx(
        3.0
    )


def test_a_brief_test_times_one_assignment_and_says_it_stopped_short(hebi: Catalog) -> None:
    """The arc with 6 kg held 0.5 m out in 3 s: the brief test times the X5-1 alone, turns
    it away (its RMS torque over the rating) and says the other assignments are untried;
    the full test goes on to the X5-4 and admits it."""
    task = copy.deepcopy(ARC)
    task["payload"] = {"mass": 6.0, "com": [0.5, 0.0, 0.0]}
    task["trajectories"][0]["duration_s"] = 3.0
    prepared = prepare(parse_task(task), hebi)
    design = Design.of(["base-plate", "X5-1", "welding-torch"])

    def cost_of(part_id: str) -> float:
        return part_cost(hebi.part(part_id), "count")

    goal = SearchOptions().goal
    brief = accept_complete(design, prepared, goal, cost_of, brief=True)
    full = accept_complete(design, prepared, goal, cost_of)
    assert (brief.stage, brief.code, brief.cut_short) == (
        Stage.DYNAMICS,
        ReasonCode.OVER_RMS,
        True,
    )
    assert (full.stage, full.choice.design, full.cut_short) == (
        Stage.ADMITTED,
        Design.of(["base-plate", "X5-4", "welding-torch"]),
        False,
    )


def _arc_held_out(objective: Any) -> dict[str, Any]:
    task = copy.deepcopy(ARC)
    task["payload"] = {"mass": 4.0, "com": [0.5, 0.0, 0.0]}
    task["objective"] = objective
    return task


def test_a_brief_test_with_ties_by_cycle_time_admits_its_first_assignment_for_now(
    hebi: Catalog,
) -> None:
    """The arc with 4 kg held 0.5 m out, ["count", "cycle_time"]: the brief test admits
    the X5-1 (the first assignment, a 3.4 s cycle) saying the rest are untimed; the full
    test times them and admits the X5-4 (2.2 s)."""
    prepared = prepare(parse_task(_arc_held_out(["count", "cycle_time"])), hebi)
    design = Design.of(["base-plate", "X5-1", "welding-torch"])

    def cost_of(part_id: str) -> float:
        return part_cost(hebi.part(part_id), prepared.task.objective)

    goal = SearchOptions().goal
    brief = accept_complete(design, prepared, goal, cost_of, brief=True)
    full = accept_complete(design, prepared, goal, cost_of)
    assert (brief.stage, brief.choice.design, brief.cut_short) == (
        Stage.ADMITTED,
        design,
        True,
    )
    assert (full.stage, full.choice.design, full.cut_short) == (
        Stage.ADMITTED,
        Design.of(["base-plate", "X5-4", "welding-torch"]),
        False,
    )
    assert brief.evaluation is not None and full.evaluation is not None
    assert full.evaluation.motion.cycle_time_s < brief.evaluation.motion.cycle_time_s - 0.5


def test_the_search_weighs_a_designs_untimed_assignments_as_ties(hebi: Catalog) -> None:
    """The same arc searched under ["count", "cycle_time"]: the X5-4, the faster of the
    assignments the goal check left untimed, is returned."""
    result = search(parse_task(_arc_held_out(["count", "cycle_time"])), hebi)
    assert result.design == Design.of(["base-plate", "X5-4", "welding-torch"])
    assert result.ties is not None and result.ties.checked >= 2


def test_a_too_heavy_payload_names_the_joint_and_the_torque(hebi: Catalog) -> None:
    """Kit A-2085-03 holding 20 kg: the reason names the joint and its torque."""
    design, prepared = _kit_task(hebi, payload={"mass": 20.0})
    ev = evaluate(design, prepared)
    torque = [r for r in ev.reasons if r.code == ReasonCode.OVER_TORQUE]
    assert torque and torque[0].joint is not None
    assert f"joint_{torque[0].joint}" in torque[0].message and "N·m" in torque[0].message


@pytest.mark.slow
@pytest.mark.parametrize("example", ["arc-1dof", "weld-seam", "window-seal", "pick-place"])
def test_every_example_runs_within_tolerance_in_simulation(hebi: Catalog, example: str) -> None:
    """The design found for each example has a timed motion within its envelopes and a
    simulated run whose tcp stays within the task's position tolerance."""
    task = parse_task(_example(example))
    result = search(task, hebi, SearchOptions(time_limit_s=8))
    assert result.evaluation is not None and result.evaluation.ok
    motion = result.evaluation.motion
    assert motion is not None and motion.simulation is not None
    assert all(j.within_envelope and j.within_rating for j in motion.joints)
    assert motion.simulation.within_tolerance
    assert motion.simulation.max_position_error_m <= task.tolerance.position


def test_a_top_tcp_speed_holds_along_the_whole_motion(hebi: Catalog) -> None:
    """max_tcp_speed_m_s of 5 cm/s: the tool point never moves faster (finite differences
    of the timed motion's forward kinematics), and the motion is that slow on average."""
    design, prepared = _kit_task(hebi, trajectory={"max_tcp_speed_m_s": 0.05})
    ev = evaluate(design, prepared)
    assert ev.ok
    motion = ev.motion.sampled[0]
    parts = design.parts(hebi)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext(), with_geometry=False)
    points = []
    for q in motion.q_rad:
        pin.framesForwardKinematics(arm.model, arm.data, q)
        points.append(np.array(arm.data.oMf[arm.tcp_frame].translation))
    steps = np.linalg.norm(np.diff(np.array(points), axis=0), axis=1)
    speed = steps / np.diff(motion.t_s)
    assert speed.max() <= 0.05 * 1.01
    assert steps.sum() / motion.duration_s > 0.05 * 0.5


def test_user_times_too_fast_exceed_the_envelope_naming_joint_time_and_figures(
    hebi: Catalog,
) -> None:
    """The kit's motion given t over 1 s (slow enough for every joint's no-load speed):
    over_envelope, with the joint, the time, the torque needed and the envelope there."""
    design = kit("A-2085-03", hebi)
    rng = np.random.default_rng(3)
    qs = smooth_motion(rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3), 12)
    frames = fk_frames(design, hebi, qs)
    for k, frame in enumerate(frames):
        frame["t"] = 1.0 * k / (len(frames) - 1)
    ev = evaluate(design, prepare(parse_task(task_json("gripper", frames)), hebi))
    over = [r for r in ev.reasons if r.code == ReasonCode.OVER_ENVELOPE]
    assert over and over[0].joint is not None
    joint = ev.motion.joints[over[0].joint - 1]
    assert over[0].message == (
        f"joint_{joint.joint} {joint.part_id} needs {joint.peak_torque_nm:.2f} N·m at "
        f"t = {joint.peak_time_s:.2f} s of 'path', envelope {joint.envelope_at_peak_nm:.2f} "
        f"at {joint.speed_at_peak_rad_s:.2f} rad/s"
    )
    assert joint.peak_torque_nm > joint.envelope_at_peak_nm


def test_a_controller_that_cannot_follow_fails_in_simulation(hebi: Catalog) -> None:
    """Feedback at 400 Hz is too stiff for the simulation's step and shakes the arm off its
    motion: the verdict is tracking, naming the frame the tcp misses most and by how much."""
    from core.evaluation.solve import EvaluatorOptions
    from core.motion.dynamics import DynamicsOptions
    from core.motion.simulate import SimulationOptions

    design, prepared = _kit_task(hebi, trajectory={"duration_s": 4.0})
    stiff = DynamicsOptions(simulation=SimulationOptions(bandwidth_hz=400.0))
    ev = evaluate(design, prepared, EvaluatorOptions(dynamics=stiff))
    assert [r.code for r in ev.reasons] == [ReasonCode.TRACKING]
    sim = ev.motion.simulation
    assert sim is not None and not sim.within_tolerance
    assert f"by {sim.max_position_error_m * 1000:.2f} mm" in ev.reasons[0].message


WINDOW_ARM = {
    "parts": [
        {"part": p}
        for p in (
            "base-plate", "X8-3", "link-400-0", "X8-3", "X5HeavyLeftOutside", "X8-9",
            "X5HeavyRightOutside", "X5-4", "link-500-180", "X5-1", "X5LightLeft", "X5-1",
            "sealing-gun",
        )
    ]
}  # fmt: skip


def test_a_dense_path_is_timed_as_fast_as_a_sparse_one_and_tracked_in_simulation(
    hebi: Catalog,
) -> None:
    """The window outline at 918 frames (closer than the tolerance: the IK solutions
    form a staircase) is timed within 20 % of the same outline at 230 frames and passes
    its simulated run; a spline through every frame took 20 s and missed by 24 mm."""
    from examples.generate import window_seal

    cycles = {}
    for samples in (230, 918):
        raw = window_seal()
        raw["trajectories"][0]["samples"] = samples
        evaluation = evaluate(Design.from_json(WINDOW_ARM, hebi), prepare(parse_task(raw), hebi))
        assert evaluation.ok and evaluation.motion is not None, evaluation.reasons
        cycles[samples] = evaluation.motion.cycle_time_s
    assert cycles[918] <= 1.2 * cycles[230]


def test_a_trajectory_of_one_pose_repeated_is_held_still_in_no_time(hebi: Catalog) -> None:
    """The weld seam's two frames made one pose, untimed, resampled to 25: a design holds
    it, and its motion takes 0 s (TOPP-RA has no path to time)."""
    task = _example("weld-seam")
    frames = task["trajectories"][0]["frames"]
    frames[1] = dict(frames[0])
    for frame in frames:
        del frame["t"]
    prepared = prepare(parse_task(task), hebi)
    result = search(prepared, hebi, SearchOptions(time_limit_s=30))
    assert result.evaluation is not None and result.evaluation.motion is not None
    assert result.evaluation.motion.cycle_time_s == 0.0
