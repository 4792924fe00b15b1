"""The benchmark's runs and report, on the 1-DoF arc (real searches, a fraction of a second)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bench import cycle, placement, unseen
from bench.__main__ import EXTRA, SOLVERS, UNBATCHED, main, report, run_one
from bench.budget import run_cancelled, run_limited
from bench.proofs import proofs_table

TASKS = Path(__file__).resolve().parents[1] / "bench" / "tasks"


def _raw() -> dict[str, dict[str, list[dict[str, object]]]]:
    task = json.loads((TASKS / "arc-1dof.json").read_text())
    solvers = {"armsynth ε=0": SOLVERS["armsynth ε=0"], UNBATCHED: EXTRA[UNBATCHED][0]}
    return {
        "arc-1dof": {n: [run_one(task, s, 5.0, 2) for _ in range(2)] for n, s in solvers.items()}
    }


def test_a_run_records_a_valid_design_and_when_it_came() -> None:
    """The arc: found, valid, 2 parts, gap 0, and a kit-sized design no later than the end."""
    run = _raw()["arc-1dof"]["armsynth ε=0"][0]
    assert (run["found"], run["valid"], run["cost"], run["gap"]) == (True, True, 2.0, 0.0)
    assert 0 < run["first_s"] <= run["original_s"] <= run["total_s"]


def test_the_report_shows_each_solver_and_batched_scoring_side_by_side() -> None:
    """One table row per solver (2 of 2 runs found, cost 2, gap 0), then one design at a
    time against batched, per time measured."""
    text = report(_raw(), {"text": "(evaluator)\n"}, "a test machine", 2, 5.0, False)
    assert "| arc-1dof | 1 | armsynth ε=0 | 2/2 | 2 | 0 |" in text
    assert f"| arc-1dof | 1 | {UNBATCHED} | 2/2 | 2 | 0 |" in text
    speed = text.split("## Batched scoring against one design at a time")[1]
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


def test_a_catalog_with_more_lengths_has_families_of_them_and_keeps_the_kits(
    tmp_path: Path,
) -> None:
    """The 12-extension copy: 48 links in 4 families of 12, and every kit loads in it."""
    from bench.catalog_size import EXTENSIONS_M
    from core.model.catalog import load_catalog
    from core.model.design import check_design
    from parts_catalog.generate import write_hebi_with_extensions
    from tests.helpers import KITS, kit

    catalog = load_catalog(write_hebi_with_extensions(tmp_path, EXTENSIONS_M["12 extensions"]))
    links = [p for p in catalog if p.kind.value == "link"]
    assert len(links) == 48
    assert sorted({len(f.members) for f in catalog.link_families.values()}) == [12]
    assert len({f.members for f in catalog.link_families.values()}) == 4
    for name in KITS:
        check_design(kit(name, catalog), catalog)


@pytest.mark.slow
def test_the_catalog_size_benchmark_runs_each_search_on_each_catalog() -> None:
    """kit-3dof: seven rows (3 catalogs × relaxed or not, and the cut links relaxed),
    each proven optimal at the kit's 6 parts, in a table."""
    from bench.catalog_size import catalog_size_benchmark

    result = catalog_size_benchmark(("kit-3dof",), runs=1, time_limit_s=30.0)
    assert [(r["catalog"], r["search"]) for r in result["rows"]] == [
        *(
            (c, s)
            for c in ("shipped (5)", "12 extensions", "24 extensions")
            for s in ("relaxed", "each link")
        ),
        ("cut to length", "relaxed"),
    ]
    assert {(r["runs"][0]["status"], r["runs"][0]["cost"]) for r in result["rows"]} == {
        ("optimal", 6.0)
    }
    assert result["text"].count("| kit-3dof |") == 7


def _share_compiled_kernels(source: Path, clone: Path) -> None:
    """Numba's cache of ``source``'s engine copied into ``clone``, each source file the
    two share given its modification time (numba checks it), so that the clone does not
    compile its kernels again (tens of seconds)."""
    for cached in source.glob("core/**/__pycache__/*.nb[ic]"):
        copy = clone / cached.relative_to(source)
        copy.parent.mkdir(exist_ok=True)
        shutil.copy2(cached, copy)
    for module in source.glob("core/**/*.py"):
        theirs = clone / module.relative_to(source)
        if theirs.is_file() and theirs.read_bytes() == module.read_bytes():
            stat = module.stat()
            os.utime(theirs, ns=(stat.st_atime_ns, stat.st_mtime_ns))


@pytest.mark.slow
def test_side_by_side_runs_both_checkouts_in_turn(tmp_path: Path) -> None:
    """A baseline checkout (a clone of this one) against this one on kit-3dof, twice:
    two runs a side, each proven optimal at 6 parts, and one table row with the ratio."""
    from bench.side_by_side import HERE, side_by_side

    baseline = tmp_path / "baseline"
    subprocess.run(["git", "clone", "-q", str(HERE), str(baseline)], check=True, timeout=120)
    _share_compiled_kernels(HERE, baseline)
    result = side_by_side(baseline, ("kit-3dof",), runs=2, time_limit_s=60)
    (row,) = result["rows"]
    outcomes = [(r["status"], r["cost"]) for side in row["runs"].values() for r in side]
    assert outcomes == [("optimal", 6.0)] * 4
    ratio = row["this_s"] / row["baseline_s"]
    assert result["text"].splitlines()[2].startswith(f"| kit-3dof | {row['baseline_s']:.2f} s")
    assert f"{ratio:.2f}×" in result["text"]


@pytest.mark.slow
def test_the_proofs_benchmark_gives_a_row_per_task_with_its_proof() -> None:
    """bench.proofs on the arc, twice: one row, found 2/2, cost 2, gap 0, proven."""
    table = proofs_table(["arc-1dof"], 2, 5.0)
    (row,) = [line for line in table.splitlines() if line.startswith("| arc-1dof |")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert (cells[1], cells[2], cells[3], cells[6]) == ("2/2", "2.0", "0.0", "optimal")


def test_the_budget_benchmark_times_a_proof_and_a_cancel() -> None:
    """bench.budget on two unseen tasks: the long reach is proven (its proof time is its
    end), and a stop asked 3 s into the unreachable seam's 60 s search returns within 2 s."""
    proven = run_limited(unseen.long_reach_up(), 20.0)
    latency = run_cancelled(unseen.far_seam())
    assert (proven["ended_by"], proven["proof_s"]) == ("proof", proven["ended_s"])
    assert latency <= 2.0


@pytest.mark.slow
def test_the_placement_benchmark_runs_a_task_with_its_base_free() -> None:
    """bench.placement's 4-joint kit motion, its 0.4 m box moved 0.15 m off, on a 1 cm
    grid: proven, and the base chosen inside the box, on the grid."""
    task = json.loads((TASKS / "kit-4dof.json").read_text())
    row = placement.run(
        placement.variant(task, placement.REGIONS["box, 1 cm grid"], placement.SHIFT_M), 60
    )
    steps = np.array(row["offset_m"]) / 0.01
    assert row["ended_by"] == "proof" and row["proof_s"] is not None
    assert max(abs(v) for v in row["offset_m"]) <= 0.2 + 1e-9
    assert np.allclose(steps, np.round(steps), atol=1e-6)


@pytest.mark.slow
def test_the_cycle_benchmark_runs_the_two_seam_weld() -> None:
    """bench.cycle's two-seam weld: proven, valid, its move over the fixture planned (not
    straight), and the transition's share of the cycle between 0 and 1."""
    row = cycle.run(cycle.tasks()["two-seam-weld"], 30.0)
    assert (row["ended_by"], row["ok"]) == ("proof", True)
    assert (row["planned"], row["straight"]) == (1, 0)
    assert 0 < row["transition_share"] < 1


@pytest.mark.slow
def test_the_timor_benchmark_runs_each_tool_and_checks_the_others_result(
    tmp_path: Path,
) -> None:
    """The two reach goals on IMPROV, 10 s a search: armsynth finds a design Timor
    accepts at its joint values; Timor's exhaustive iterator finds one armsynth's
    evaluator accepts, of the same cost (its genetic algorithm's long designs can take
    armsynth's evaluator minutes: the benchmark's, not the suite's)."""
    from bench.timor.compare import improv_with_costs, run_task
    from core.interop.timor_modules import convert_modules

    modules_json = improv_with_costs(tmp_path)
    converted = convert_modules(modules_json, tmp_path / "catalog", name="improv")
    row = run_task("two reach goals", converted, modules_json, tmp_path, 10.0, 0, ("exhaustive",))
    mine, theirs = row["armsynth"], row["exhaustive"]
    assert (mine["timor_accepts"], theirs["armsynth_accepts"]) == (True, True)
    assert (mine["cost"], theirs["best"]["cost"]) == (4.0, 4.0)
