"""Notes on a found design that its cost does not show: joints that never move, links
folded back on an earlier link, the least clearance to each obstacle, and, under the part
count objective, the hint that equal-count arms tie.

They are read off the design's final evaluation (its frames' joint values and
clearances) and the arm the evaluator builds (`core.kinematics.arm.build_arm`, with a
point frame at each link's input and output), so they say what the evaluated arm does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import pinocchio as pin

from core.evaluation.result import Evaluation
from core.kinematics.arm import ArmContext, build_arm
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import PartKind

STILL_RAD = math.radians(0.1)  # a joint whose span over every frame is under this never moves
FOLDED_DEG = 150.0  # two links at more than this to each other are folded back
SELF = "self"  # the clearance key of the arm against itself


class NoteKind(StrEnum):
    STILL_JOINT = "still_joint"
    FOLDED_LINK = "folded_link"
    CLEARANCE = "clearance"
    OBJECTIVE_TIE = "objective_tie"


@dataclass(frozen=True, slots=True)
class DesignNote:
    """One note: its kind, a sentence, and what it is about (a joint's number, a part's
    chain index, an obstacle's name) with its figure (rad, degrees, m) when it has one."""

    kind: NoteKind
    message: str
    joint: int | None = None
    part: int | None = None
    obstacle: str | None = None
    value: float | None = None


def design_notes(
    design: Design,
    catalog: Catalog,
    evaluation: Evaluation,
    context: ArmContext,
    objective: object = "count",
) -> tuple[DesignNote, ...]:
    """The notes on ``design`` from its final evaluation (see the module); ``context``
    is the task's (`PreparedTask.context`), ``objective`` the task's objective."""
    frames = [
        (t.name, k, np.asarray(f.q_rad, dtype=float))
        for t in evaluation.trajectories
        for k, f in enumerate(t.frames)
        if f.reached
    ]
    notes: list[DesignNote] = []
    if frames:
        # a joint still at every frame may still move between them: the cycle's moves count
        moves = [
            np.asarray(q, dtype=float)
            for t in (evaluation.cycle.transitions if evaluation.cycle is not None else ())
            for q in t.waypoints_rad
        ]
        notes += _still_joints(design, catalog, [q for _, _, q in frames] + moves, bool(moves))
        notes += _folded_links(design, catalog, context, [q for _, _, q in frames])
    notes += _clearances(evaluation)
    if objective == "count":
        notes.append(
            DesignNote(
                NoteKind.OBJECTIVE_TIE,
                'The part count ties every arm with as many parts: the objective "price" or '
                '"mass" picks the cheapest or lightest of them.',
            )
        )
    return tuple(notes)


def _still_joints(
    design: Design, catalog: Catalog, qs: list[np.ndarray], moves: bool = False
) -> list[DesignNote]:
    values = np.stack(qs)
    actuators = [p for p in design.parts(catalog) if p.actuator is not None]
    notes = []
    for j in range(values.shape[1]):
        span = float(values[:, j].max() - values[:, j].min())
        if span < STILL_RAD:
            at = float(np.mean(values[:, j]))
            notes.append(
                DesignNote(
                    NoteKind.STILL_JOINT,
                    f"joint_{j + 1} ({actuators[j].id}) stays at {at:.3f} rad on every frame"
                    + (" and every move between them" if moves else "")
                    + ": a fixed bracket could take its actuator's place.",
                    joint=j + 1,
                    value=at,
                )
            )
    return notes


def _folded_links(
    design: Design, catalog: Catalog, context: ArmContext, qs: list[np.ndarray]
) -> list[DesignNote]:
    parts = design.parts(catalog)
    links = [i for i, p in enumerate(parts) if p.kind == PartKind.LINK and p.output is not None]
    if len(links) < 2:
        return []
    points: list[tuple[int, tuple[float, float, float]]] = []
    for i in links:
        points += [(i, (0.0, 0.0, 0.0)), (i, parts[i].output_in_part().xyz_m)]
    arm = build_arm(
        list(zip(parts, design.chain, strict=True)), context, points=points, with_geometry=False
    )
    smallest = np.full(len(links) - 1, math.inf)
    for q in qs:
        pin.framesForwardKinematics(arm.model, arm.data, q)
        ends = [arm.data.oMf[f].translation for f in arm.point_frames]
        directions = [ends[2 * k + 1] - ends[2 * k] for k in range(len(links))]
        for k in range(len(links) - 1):
            a, b = directions[k], directions[k + 1]
            cosine = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-300))
            angle = math.degrees(math.acos(max(-1.0, min(1.0, cosine))))
            smallest[k] = min(smallest[k], angle)
    notes = []
    for k, angle in enumerate(smallest):
        if angle > FOLDED_DEG:
            first, second = links[k], links[k + 1]
            notes.append(
                DesignNote(
                    NoteKind.FOLDED_LINK,
                    f"{parts[second].id} (part {second}) folds back along {parts[first].id} "
                    f"(part {first}): at least {angle:.0f}° between them on every frame.",
                    part=second,
                    value=float(angle),
                )
            )
    return notes


def _clearances(evaluation: Evaluation) -> list[DesignNote]:
    least: dict[str, tuple[float, str, int]] = {}
    for trajectory in evaluation.trajectories:
        for k, frame in enumerate(trajectory.frames):
            for name, distance in frame.clearance_m:
                if name != SELF and (name not in least or distance < least[name][0]):
                    least[name] = (float(distance), trajectory.name, k)
    return [
        DesignNote(
            NoteKind.CLEARANCE,
            f"The arm passes {distance * 1000:.1f} mm from {name} (frame {k} of {where!r}).",
            obstacle=name,
            value=distance,
        )
        for name, (distance, where, k) in sorted(least.items(), key=lambda item: item[1][0])
    ]
