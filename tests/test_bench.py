"""The benchmark's runs and report, on the 1-DoF arc (real searches, a fraction of a second)."""

from __future__ import annotations

import json
from pathlib import Path

from bench.__main__ import BEFORE, EXTRA, SOLVERS, main, report, run_one

TASKS = Path(__file__).resolve().parents[1] / "bench" / "tasks"


def _raw() -> dict[str, dict[str, list[dict[str, object]]]]:
    task = json.loads((TASKS / "arc-1dof.json").read_text())
    solvers = {"armsynth ε=0": SOLVERS["armsynth ε=0"], BEFORE: EXTRA[BEFORE][0]}
    return {
        "arc-1dof": {n: [run_one(task, s, 5.0, 2) for _ in range(2)] for n, s in solvers.items()}
    }


def test_a_run_records_a_valid_design_and_when_it_came() -> None:
    """The arc: found, valid, 2 parts, gap 0, and a kit-sized design no later than the end."""
    run = _raw()["arc-1dof"]["armsynth ε=0"][0]
    assert (run["found"], run["valid"], run["cost"], run["gap"]) == (True, True, 2.0, 0.0)
    assert 0 < run["first_s"] <= run["original_s"] <= run["total_s"]


def test_the_report_shows_each_solver_and_the_speed_pass_side_by_side() -> None:
    """One table row per solver (2 of 2 runs found, cost 2, gap 0), then before/after."""
    text = report(_raw(), {"text": "(evaluator)\n"}, "a test machine", 2, 5.0, False)
    assert "| arc-1dof | 1 | armsynth ε=0 | 2/2 | 2 | 0 |" in text
    assert f"| arc-1dof | 1 | {BEFORE} | 2/2 | 2 | 0 |" in text
    speed = text.split("## The speed pass, side by side")[1]
    assert speed.count("| arc-1dof |") == 3  # first valid, kit-sized, total


def test_the_report_can_be_rebuilt_from_the_raw_json(tmp_path: Path) -> None:
    """--report-only writes RESULTS.md and the plot from a results file."""
    data = {
        "machine": "a test machine",
        "runs": 2,
        "time_limit_s": 5.0,
        "raw": _raw(),
        "evaluator": {"text": "(evaluator)\n"},
    }
    (tmp_path / "results.json").write_text(json.dumps(data))
    assert main(["--report-only", str(tmp_path / "results.json"), "--out", str(tmp_path)]) == 0
    assert "a test machine" in (tmp_path / "RESULTS.md").read_text()
    assert (tmp_path / "time_vs_dof.png").read_bytes()[:4] == b"\x89PNG"
