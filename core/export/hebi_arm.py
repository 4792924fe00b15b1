"""The package's files for HEBI's Arm API: ``hebi/arm.cfg.yaml`` (HEBI's config format,
`hebi.config.load_config`: the HRDF, the modules' family and names), ``hebi/waypoints.csv``
(each trajectory's frames as waypoints with the time since the previous one, the form
HEBI's goals take, and the timed motion's velocities and accelerations there) and
``hebi/run_arm.py``, which plays them on an arm (``--dry-run``: plans them with HEBI's
trajectory solver, no arm needed).

Gains are not written: HEBI ships tuned gains for each actuator and kit, and an arm's
owner starts from those (the config's ``gains`` key takes the file)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from core.evaluation.result import Evaluation
from core.motion.results import TimedTrajectory

FAMILY = "armsynth"  # the modules' family the config names: set it to your arm's


def arm_config(name: str, dof: int) -> str:
    """``arm.cfg.yaml``: HEBI's Arm API config of the package's arm."""
    names = ", ".join(f"joint_{k + 1}" for k in range(dof))
    return (
        "# HEBI Arm API config (hebi.config.load_config / hebi.arm.create_from_config),\n"
        "# written by armsynth. Set families and names to your modules' (Scope shows\n"
        "# them), and add `gains: <your kit's gains.xml>`: HEBI ships tuned gains.\n"
        "version: 1.0\n"
        f"families: [{FAMILY}]\n"
        f"names: [{names}]\n"
        f"hrdf: ../hrdf/{name}.hrdf\n"
        "user_data:\n"
        "  waypoints: waypoints.csv\n"
    )


def _at(motion: TimedTrajectory, times_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` (samples × joints) of ``motion`` interpolated at ``times_s``."""
    return np.stack(
        [np.interp(times_s, motion.t_s, values[:, j]) for j in range(values.shape[1])], axis=1
    )


def write_waypoints(path: Path, evaluation: Evaluation, turns: list[np.ndarray]) -> None:
    """``waypoints.csv``: per trajectory, each frame's joint values (shifted by whole
    turns as ``trajectory.csv``), the time since the trajectory's previous frame
    (``duration_s``; 0 at its first frame, where the arm goes first) and the timed
    motion's velocities and accelerations there."""
    assert evaluation.motion is not None
    sampled = evaluation.motion.sampled
    n = sampled[0].q_rad.shape[1] if sampled else 0
    header = ["trajectory", "frame", "duration_s"]
    for what in ("joint", "velocity", "acceleration"):
        header += [f"{what}_{k + 1}" for k in range(n)]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        for motion, shift in zip(sampled, turns, strict=True):
            times = np.asarray(motion.frame_times_s, dtype=float)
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

    python run_arm.py             # the arm of arm.cfg.yaml: each trajectory in turn
    python run_arm.py --dry-run   # plan the waypoints with HEBI's solver, no arm

Each trajectory starts with a move to its first waypoint (--approach s), then follows its
waypoints with the durations in waypoints.csv. Moves between trajectories are not
planned around obstacles: keep the cell clear, or add your own."""

import argparse
import csv
import os
import time

import hebi
import hebi.arm
import hebi.config
import hebi.robot_model
import hebi.trajectory
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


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
    return goal


def play(arm, goal):
    arm.set_goal(goal)
    while not arm.at_goal:
        arm.update()
        arm.send()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dry-run", action="store_true", help="plan only, no arm")
    parser.add_argument("--approach", type=float, default=3.0, help="s to each first waypoint")
    args = parser.parse_args()
    config = hebi.config.load_config(os.path.join(HERE, "arm.cfg.yaml"))
    waypoints = plans(os.path.join(HERE, config.user_data["waypoints"]))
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
    for name, (durations, q, qd, qdd) in waypoints.items():
        print(f"{name}: to its first waypoint, then {len(durations) - 1} more")
        approach = hebi.arm.Goal(arm.size)
        approach.add_waypoint(t=args.approach, position=q[0])
        play(arm, approach)
        play(arm, goal_of(durations, q, qd, qdd))


if __name__ == "__main__":
    main()
'''
