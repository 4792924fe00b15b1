"""Notes on a found design: joints that never move, links folded back, the least clearance
to each obstacle, and the count objective's ties."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from core.evaluation.notes import NoteKind, design_notes
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.export.urdf import part_link_name, write_urdf
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.task import parse_task
from tests.helpers import WELD_SEAM_PARTS, fk_frames, smooth_motion, task_json

Q0 = np.array([0.3, 0.8, -1.2, 0.4])
AMPLITUDE = np.array([0.2, 0.15, 0.25, 0.3])
FULL = EvaluatorOptions(clearance=True, check_torque=False)


@pytest.fixture(scope="module")
def design(hebi: Catalog) -> Design:
    return Design.of(list(WELD_SEAM_PARTS))


def _notes(design: Design, catalog: Catalog, qs: list[np.ndarray], **task: object):
    prepared = prepare(
        parse_task(task_json("welding-torch", fk_frames(design, catalog, qs), **task)), catalog
    )
    evaluation = evaluate(design, prepared, FULL, [[qs[0]]])
    assert evaluation.frames_reached == len(qs)
    objective = prepared.task.objective
    return evaluation, design_notes(design, catalog, evaluation, prepared.context, objective)


def test_a_joint_held_still_on_every_frame_is_named_with_its_value(
    design: Design, hebi: Catalog
) -> None:
    """Joint 3 held at -1.2 rad while the others move: one still-joint note, joint 3."""
    amplitude = AMPLITUDE.copy()
    amplitude[2] = 0.0
    _, notes = _notes(design, hebi, smooth_motion(Q0, amplitude, 12), objective="price")
    still = [n for n in notes if n.kind == NoteKind.STILL_JOINT]
    assert [(n.joint, round(n.value or 0, 3)) for n in still] == [(3, -1.2)]
    assert still[0].message.startswith("joint_3 (X5-1) stays at -1.200 rad on every frame")


def test_joints_that_move_get_no_still_joint_note(design: Design, hebi: Catalog) -> None:
    _, notes = _notes(design, hebi, smooth_motion(Q0, AMPLITUDE, 12), objective="price")
    assert [n for n in notes if n.kind == NoteKind.STILL_JOINT] == []


def _link_angle_deg(design: Design, catalog: Catalog, q: np.ndarray, tmp: Path) -> float:
    """The angle between the weld arm's two links at ``q``, read off its URDF (each link
    from its own origin to the next part's)."""
    urdf = write_urdf(design, catalog, tmp, "arm")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    parts = design.parts(catalog)

    def origin(index: int) -> np.ndarray:
        return data.oMf[model.getFrameId(part_link_name(index, parts[index]))].translation

    first, second = origin(3) - origin(2), origin(5) - origin(4)
    cosine = first @ second / np.linalg.norm(first) / np.linalg.norm(second)
    return math.degrees(math.acos(float(np.clip(cosine, -1, 1))))


def test_links_folded_back_on_every_frame_are_named(
    design: Design, hebi: Catalog, tmp_path: Path
) -> None:
    """With joint 2 where the URDF puts the two links at more than 150° (folded), the
    note names the second link; where they are at less than 120°, there is none."""
    sweep = np.linspace(-np.pi, np.pi, 73)
    angles = [
        _link_angle_deg(design, hebi, np.array([0.3, q2, -1.2, 0.4]), tmp_path) for q2 in sweep
    ]
    folded = float(sweep[int(np.argmax(angles))])
    open_ = float(sweep[int(np.argmin(angles))])
    assert max(angles) > 160 and min(angles) < 120
    still_folded = np.array([0.3, folded, -1.2, 0.4])
    _, notes = _notes(
        design, hebi, smooth_motion(still_folded, np.array([0.3, 0.02, 0.3, 0.3]), 10)
    )
    (note,) = [n for n in notes if n.kind == NoteKind.FOLDED_LINK]
    assert note.part == 4 and note.value is not None and note.value > 150
    assert note.message.startswith("link-325-180 (part 4) folds back along link-250-90 (part 2)")
    straight = np.array([0.3, open_, -1.2, 0.4])
    _, notes = _notes(design, hebi, smooth_motion(straight, np.array([0.3, 0.02, 0.3, 0.3]), 10))
    assert [n for n in notes if n.kind == NoteKind.FOLDED_LINK] == []


def test_the_least_clearance_to_each_obstacle_is_the_evaluation_s(
    design: Design, hebi: Catalog
) -> None:
    """Two boxes: one clearance note each, nearest first, with the least distance over
    every frame the evaluation measured (m), and the frame where it is."""
    obstacles = [
        {"name": "near", "box": {"size": [0.1, 0.1, 0.1]}, "pose": {"xyz": [0.0, 0.45, 0.2]}},
        {"name": "far", "box": {"size": [0.1, 0.1, 0.1]}, "pose": {"xyz": [-0.8, -0.8, 0.2]}},
    ]
    evaluation, notes = _notes(design, hebi, smooth_motion(Q0, AMPLITUDE, 12), obstacles=obstacles)
    clearance = [n for n in notes if n.kind == NoteKind.CLEARANCE]
    assert [n.obstacle for n in clearance] == ["near", "far"]
    for note in clearance:
        measured = [
            dict(f.clearance_m)[note.obstacle] for t in evaluation.trajectories for f in t.frames
        ]
        assert note.value == min(measured)
        k = measured.index(min(measured))
        where = f"(frame {k} of 'path')"
        assert note.message == (
            f"The arm passes {min(measured) * 1000:.1f} mm from {note.obstacle} {where}."
        )


def test_the_count_objective_notes_its_ties_and_price_does_not(
    design: Design, hebi: Catalog
) -> None:
    qs = smooth_motion(Q0, AMPLITUDE, 8)
    _, counted = _notes(design, hebi, qs)
    _, priced = _notes(design, hebi, qs, objective="price")
    assert [n.kind for n in counted if n.kind == NoteKind.OBJECTIVE_TIE] == [NoteKind.OBJECTIVE_TIE]
    assert [n for n in priced if n.kind == NoteKind.OBJECTIVE_TIE] == []
