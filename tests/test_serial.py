"""Results as JSON (`core.model.serial`): one declaration per field, a stored result that
reads back into the same type, and results stored before it that still read."""

from __future__ import annotations

import json
import math

import pytest

from core.evaluation.result import Evaluation, FrameResult, JointLoad
from core.evaluation.solve import evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.serial import from_json, to_json
from core.model.task import parse_task
from core.motion.results import MotionResult
from jobs.contract import JobResult
from tests.helpers import ROOT, WELD_SEAM_PARTS

DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="module")
def weld_seam(hebi: Catalog) -> Evaluation:
    task = parse_task(json.loads((ROOT / "examples" / "weld-seam.json").read_text()))
    evaluation = evaluate(Design.of(list(WELD_SEAM_PARTS)), prepare(task, hebi))
    assert evaluation.ok and evaluation.motion is not None
    return evaluation


def test_an_evaluation_read_back_from_its_json_writes_the_same_json(
    weld_seam: Evaluation,
) -> None:
    written = to_json(weld_seam)
    assert to_json(from_json(Evaluation, json.loads(json.dumps(written)))) == written


def test_a_motion_read_back_keeps_its_figures_but_not_its_samples(weld_seam: Evaluation) -> None:
    motion = weld_seam.motion
    assert motion is not None and motion.sampled
    again = from_json(MotionResult, to_json(motion))
    assert (again.sampled, again.cycle_time_s, again.joints[0].part_id) == (
        (),
        round(motion.cycle_time_s, 6),
        motion.joints[0].part_id,
    )


def test_json_names_a_part_part_and_writes_what_a_load_derives() -> None:
    load = JointLoad(2, "X5-4", 3.5, 4.0, "seam", 7)
    assert to_json(load) == {
        "joint": 2,
        "part": "X5-4",
        "max_torque_nm": 3.5,
        "continuous_torque_nm": 4.0,
        "trajectory": "seam",
        "frame": 7,
        "ok": True,
    }


def test_a_non_finite_error_is_written_null_and_read_back_infinite() -> None:
    frame = FrameResult((0.1234567891234,), math.inf, 0.5, False, clearance_m=(("table", 0.02),))
    written = to_json(frame)
    assert (written["q_rad"], written["position_error_m"], written["clearance_m"]) == (
        [0.123456789],
        None,
        {"table": 0.02},
    )
    assert from_json(FrameResult, written).position_error_m == math.inf


@pytest.mark.parametrize("name", ["job-result-c6a9db9.json", "job-result-failed-c6a9db9.json"])
def test_a_result_stored_by_the_previous_release_still_reads(name: str) -> None:
    """Rows written before results had one schema (commit c6a9db9: reasons without their
    empty fields, dicts for the acceptance test) read into today's `JobResult`."""
    stored = (DATA / name).read_text()
    result = JobResult.model_validate_json(stored)
    assert result.verdict == json.loads(stored)["verdict"]
