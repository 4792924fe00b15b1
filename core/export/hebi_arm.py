"""The package's files for HEBI's Arm API: ``hebi/arm.cfg.yaml`` (HEBI's config format,
`hebi.config.load_config`: the HRDF, the modules' family and names, the gains, gravity
and dynamics compensation), ``hebi/gains.xml`` (HEBI's gains format), ``hebi/waypoints.csv``
(each trajectory's frames as waypoints with the time since the previous one, the form
HEBI's goals take, and the timed motion's velocities and accelerations there) and
``hebi/run_arm.py``, which plays them on an arm (``--dry-run``: plans them with HEBI's
trajectory solver; ``--imitation``: plays them through HEBI's Arm API on the SDK's
imitation group; neither needs an arm).

The gains are the outer loop the simulated run closes (`core.motion.simulate.feedback_gains`
at the home pose) in HEBI's control strategy 4, where the position loop's output is an
effort: ``kp`` in N·m/rad, ``kd`` in N·m·s/rad, the output limited to the actuator's peak
torque, the velocity target to its no-load speed, the effort target to its peak. The
inner velocity and effort loops are not written, so each module keeps its own (HEBI
tunes them per actuator at the factory); a kit's gains file from HEBI can replace this
one in the config."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from core.evaluation.result import Evaluation
from core.export.motion_files import segments
from core.model.parts import ActuatorSpec
from core.motion.results import TimedTrajectory

FAMILY = "armsynth"  # the modules' family the config names: set it to your arm's


COMPENSATION_RAMP_S = 1.0  # gravity and dynamics compensation ramp in over this (s)
TRANSITION_WAYPOINT_S = 0.1  # a transition's waypoints are at most this far apart (s)


def arm_config(name: str, dof: int) -> str:
    """``arm.cfg.yaml``: HEBI's Arm API config of the package's arm."""
    names = ", ".join(f"joint_{k + 1}" for k in range(dof))
    return (
        "# HEBI Arm API config (hebi.config.load_config / hebi.arm.create_from_config),\n"
        "# written by armsynth. Set families and names to your modules' (Scope shows\n"
        "# them). gains.xml holds the position loop armsynth simulated; a kit's gains\n"
        "# file from HEBI can replace it.\n"
        "version: 1.1\n"
        f"families: [{FAMILY}]\n"
        f"names: [{names}]\n"
        f"hrdf: ../hrdf/{name}.hrdf\n"
        "gains:\n"
        "  default: gains.xml\n"
        "feedback_frequency: 100\n"
        "command_lifetime: 0.25\n"
        "plugins:\n"
        "  - type: GravityCompensationEffort\n"
        "    name: gravComp\n"
        "    enabled: true\n"
        f"    ramp_time: {COMPENSATION_RAMP_S}\n"
        "  - type: DynamicsCompensationEffort\n"
        "    name: dynamicsComp\n"
        "    enabled: true\n"
        f"    ramp_time: {COMPENSATION_RAMP_S}\n"
        "user_data:\n"
        "  waypoints: waypoints.csv\n"
    )


def gains_xml(kp_nm_rad: np.ndarray, kd_nm_s_rad: np.ndarray, actuators: list[ActuatorSpec]) -> str:
    """``gains.xml``: HEBI's group gains of the position loop (see the module)."""

    def row(values: list[float] | np.ndarray) -> str:
        return " ".join(f"{float(v):.6g}" for v in values)

    n = len(actuators)
    peak = [a.peak_torque_nm for a in actuators]
    speed = [a.max_speed_rad_s for a in actuators]
    return f"""<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- HEBI group gains written by armsynth: control strategy 4, the position loop the
     simulated run closed (kp N*m/rad, kd N*m*s/rad) at the home pose, limited to each
     actuator's peak torque and no-load speed. The velocity and effort loops' gains are
     left to the modules' own. -->
<group_gains>
  <control_strategy>{row([4] * n)}</control_strategy>
  <position>
    <kp>{row(kp_nm_rad)}</kp>
    <ki>{row([0] * n)}</ki>
    <kd>{row(kd_nm_s_rad)}</kd>
    <feed_forward>{row([0] * n)}</feed_forward>
    <min_output>{row([-p for p in peak])}</min_output>
    <max_output>{row(peak)}</max_output>
    <d_on_error>{row([1] * n)}</d_on_error>
  </position>
  <velocity>
    <min_target>{row([-s for s in speed])}</min_target>
    <max_target>{row(speed)}</max_target>
  </velocity>
  <effort>
    <min_target>{row([-p for p in peak])}</min_target>
    <max_target>{row(peak)}</max_target>
  </effort>
</group_gains>
"""


def _at(motion: TimedTrajectory, times_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` (samples × joints) of ``motion`` interpolated at ``times_s``."""
    return np.stack(
        [np.interp(times_s, motion.t_s, values[:, j]) for j in range(values.shape[1])], axis=1
    )


def write_waypoints(path: Path, evaluation: Evaluation, turns: list[np.ndarray]) -> None:
    """``waypoints.csv``: the cycle's segments in order (each trajectory, transition and
    dwell); per trajectory each frame's joint values (shifted by whole turns as
    ``trajectory.csv``), the time since the previous frame (``duration_s``; 0 at its first
    frame) and the timed motion's velocities and accelerations there; a transition's
    waypoints every `TRANSITION_WAYPOINT_S` or less, a dwell's at its two ends."""
    assert evaluation.motion is not None
    sampled = evaluation.motion.sampled
    n = sampled[0].q_rad.shape[1] if sampled else 0
    header = ["trajectory", "frame", "duration_s"]
    for what in ("joint", "velocity", "acceleration"):
        header += [f"{what}_{k + 1}" for k in range(n)]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        for motion, shift, trajectory in segments(evaluation.motion, turns):
            if trajectory:
                times = np.asarray(motion.frame_times_s, dtype=float)
            else:
                count = max(2, math.ceil(motion.duration_s / TRANSITION_WAYPOINT_S) + 1)
                times = np.linspace(0.0, motion.duration_s, count)
            q = _at(motion, times, motion.q_rad) - shift
            qd = _at(motion, times, motion.qd_rad_s)
            qdd = _at(motion, times, motion.qdd_rad_s2)
            durations = np.diff(times, prepend=times[0])
            for k in range(len(times)):
                values = [*q[k], *qd[k], *qdd[k]]
                writer.writerow(
                    [motion.name, k, f"{durations[k]:.9f}", *[f"{v:.9g}" for v in values]]
                )


RUN_ARM = '''"""Play this package's motion on a HEBI arm (written by armsynth).

    python run_arm.py                     # the arm of arm.cfg.yaml: each trajectory in turn
    python run_arm.py --dry-run           # plan the waypoints with HEBI's solver, no arm
    python run_arm.py --imitation OUT.csv # HEBI's Arm API on the SDK's imitation group
                                          # (no arm): its commands at each waypoint

The imitation run builds the arm of arm.cfg.yaml (HRDF, gains, compensation plugins) on
an imitation group, which echoes commands as feedback, and plays the motion on a clock
of its own (one tick per feedback period); OUT.csv gets the commanded position,
velocity and effort at every waypoint.

The arm first moves to the first waypoint (--approach s), then plays the cycle's
segments in order with the durations in waypoints.csv: its trajectories, the transitions
between them (planned around the task's obstacles) and its dwells, each starting where
the last one ended."""

import argparse
import csv
import os
import time

import hebi
import hebi.arm
import hebi.config
import hebi.robot_model
import hebi.trajectory
import hebi.util
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
HOLD_S = 0.01  # a one-waypoint segment (a reach goal) is held this long


def plans(path):
    """Per trajectory: durations (s), positions, velocities, accelerations (rows)."""
    out = {}
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    n = sum(1 for h in header if h.startswith("joint_"))
    for row in rows:
        values = [float(v) for v in row[3:]]
        plan = out.setdefault(row[0], ([], [], [], []))
        plan[0].append(float(row[2]))
        for k, part in enumerate((values[:n], values[n : 2 * n], values[2 * n :])):
            plan[k + 1].append(part)
    return {name: tuple(np.array(p) for p in plan) for name, plan in out.items()}


def goal_of(durations, q, qd, qdd):
    goal = hebi.arm.Goal(q.shape[1])
    for k in range(1, len(durations)):
        goal.add_waypoint(t=durations[k], position=q[k], velocity=qd[k], acceleration=qdd[k])
    if len(durations) == 1:  # a reach goal: held there for a moment
        still = np.zeros(q.shape[1])
        goal.add_waypoint(t=HOLD_S, position=q[0], velocity=still, acceleration=still)
    return goal


def play(arm, goal):
    arm.set_goal(goal)
    while not arm.at_goal:
        arm.update()
        arm.send()


class Clock:
    """The imitation run's time: one feedback period a tick, landing exactly on the
    times in ``marks`` (the waypoints') when a tick would pass one."""

    def __init__(self, period):
        self.period, self.now, self.marks = period, 0.0, []

    def __call__(self):
        after = self.now + self.period
        if self.marks and self.marks[0] < after - 1e-12:
            after = self.marks.pop(0)
        self.now = after
        return after


def world_gravity_compensation():
    """HEBI's gravity compensation with the world's gravity (-z, 9.81 m/s²) where it
    reads the base module's IMU: an imitation group has no IMU. The HRDF's base frame is
    the task's base pose in the world, so world gravity is what the IMU would give."""
    from hebi.arm import GravCompEffortPlugin

    class WorldGravityCompensation(GravCompEffortPlugin):
        def update(self, arm, dt):
            super(GravCompEffortPlugin, self).update(arm, dt)  # the ramp in
            arm.robot_model.get_grav_comp_efforts(
                arm.last_feedback.position,
                np.array([0.0, 0.0, -9.81]),
                jacobians=arm._com_jacobians,
                output=self._grav_efforts,
            )
            arm.pending_command.effort += self._grav_efforts * self._enabled_ratio
            return True

    return WorldGravityCompensation


def imitate(config, waypoints, approach_s, out_path):
    """Play the motion through HEBI's Arm API on an imitation group (see the module)."""
    from hebi.arm import DynamicCompEffortPlugin

    model = hebi.robot_model.import_from_hrdf(config.hrdf)
    n = model.dof_count
    group = hebi.util.create_imitation_group(n)
    start = hebi.GroupCommand(n)
    start.position = next(iter(waypoints.values()))[1][0]
    group.send_command(start)  # the imitation group now reports the first waypoint
    clock = Clock(1.0 / float(config.feedback_frequency or 100.0))
    kinds = {"GravityCompensationEffort": world_gravity_compensation()}
    kinds["DynamicsCompensationEffort"] = DynamicCompEffortPlugin
    plugins = [
        kinds[p["type"]](
            name=p.get("name", p["type"]), enabled=True, ramp_time=float(p.get("ramp_time", 0))
        )
        for p in config.plugins or []
        if p["type"] in kinds and p.get("enabled", True)
    ]
    arm = hebi.arm.Arm(clock, group, model, plugins=plugins)
    if config.gains and "default" in config.gains:
        assert arm.load_gains(config.gains["default"]), "the gains were not taken"
    header = ["trajectory", "frame", "t"]
    for what in ("position", "velocity", "effort"):
        header += [f"{what}_{k + 1}" for k in range(n)]
    with open(out_path, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\\n")
        writer.writerow(header)
        for number, (name, (durations, q, qd, qdd)) in enumerate(waypoints.items()):
            if number == 0:  # later segments start where the last one ended
                approach = hebi.arm.Goal(n)
                approach.add_waypoint(t=approach_s, position=q[0])
                play(arm, approach)
                arm.update()  # the approach's last command, sent: the arm is at q[0], at rest
                arm.send()
            goal = goal_of(durations, q, qd, qdd)
            arm.set_goal(goal)
            t0 = arm.trajectory.start_time
            due = [t0 + t for t in np.cumsum(durations)]
            clock.marks = list(due)
            frame = 0

            def record():
                nonlocal frame
                while frame < len(due) and abs(clock.now - due[frame]) < 1e-9:
                    c = arm.pending_command
                    values = [*c.position, *c.velocity, *c.effort]
                    writer.writerow([name, frame, f"{clock.now - t0:.9f}", *map(repr, values)])
                    frame += 1

            record()  # the first waypoint is where the goal starts
            while not arm.at_goal:
                arm.update()
                record()
                arm.send()
            print(f"{name}: {frame} of {len(due)} waypoints played")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dry-run", action="store_true", help="plan only, no arm")
    parser.add_argument("--imitation", metavar="OUT.csv", help="on HEBI's imitation group")
    parser.add_argument("--approach", type=float, default=3.0, help="s to each first waypoint")
    args = parser.parse_args()
    config = hebi.config.load_config(os.path.join(HERE, "arm.cfg.yaml"))
    waypoints = plans(os.path.join(HERE, config.user_data["waypoints"]))
    if args.imitation:
        imitate(config, waypoints, args.approach, args.imitation)
        return
    if args.dry_run:
        model = hebi.robot_model.import_from_hrdf(config.hrdf)
        for name, (durations, q, qd, qdd) in waypoints.items():
            assert q.shape[1] == model.dof_count, "the waypoints do not fit the HRDF"
            goal_of(durations, q, qd, qdd)  # HEBI's goal takes them
            times = np.cumsum(durations)
            plan = hebi.trajectory.create_trajectory(times, q.T, qd.T, qdd.T)
            print(f"{name}: {len(times)} waypoints, {plan.duration:.6f} s")
        return
    lookup = hebi.Lookup()
    time.sleep(2.0)  # modules announce themselves
    arm = hebi.arm.create_from_config(config, lookup)
    for number, (name, (durations, q, qd, qdd)) in enumerate(waypoints.items()):
        print(f"{name}: {len(durations)} waypoints")
        if number == 0:  # later segments start where the last one ended
            approach = hebi.arm.Goal(arm.size)
            approach.add_waypoint(t=args.approach, position=q[0])
            play(arm, approach)
        play(arm, goal_of(durations, q, qd, qdd))


if __name__ == "__main__":
    main()
'''
