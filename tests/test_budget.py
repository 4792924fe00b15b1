"""The budget contract: one deadline and one stop flag, kept by the search whatever the task."""

from __future__ import annotations

import json
import math
import time

import pytest

from bench.unseen import far_seam
from core.budget import Budget, OutOfBudget, StopCause
from core.evaluation.solve import evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.task import parse_task
from core.search import SearchOptions, SearchProgress, search
from core.search.result import EndCause, SearchStatus
from tests.helpers import ROOT, WELD_SEAM_PARTS

pytestmark = pytest.mark.serial  # latency bounds: run alone

WELD_DESIGN = Design.of(list(WELD_SEAM_PARTS))


def _tolerance_s(limit_s: float) -> float:
    """How far past its time limit a search may end (the contract: max(1 s, 2 %))."""
    return max(1.0, 0.02 * limit_s)


def test_a_budget_past_its_deadline_raises_time_limit() -> None:
    budget = Budget(time.perf_counter() - 1e-3)
    with pytest.raises(OutOfBudget) as raised:
        budget.check()
    assert raised.value.cause == StopCause.TIME_LIMIT


def test_a_poll_that_says_stop_raises_stopped_and_the_flag_stays() -> None:
    budget = Budget(math.inf, poll=lambda: True, poll_interval_s=0.0)
    with pytest.raises(OutOfBudget):
        budget.check()
    budget.poll = None  # the stop was said once: the budget stays stopped
    with pytest.raises(OutOfBudget) as raised:
        budget.check()
    assert raised.value.cause == StopCause.STOPPED


def test_the_poll_is_called_at_most_once_an_interval() -> None:
    calls: list[float] = []
    budget = Budget(math.inf, poll=lambda: calls.append(time.perf_counter()) is None and False)
    budget.poll_interval_s = 3600.0
    for _ in range(1000):
        budget.check()
    assert len(calls) == 1


def test_an_evaluation_whose_budget_has_run_out_raises(hebi: Catalog) -> None:
    task = parse_task(json.loads((ROOT / "examples" / "weld-seam.json").read_text()))
    prepared = prepare(task, hebi)
    with pytest.raises(OutOfBudget):
        evaluate(WELD_DESIGN, prepared, budget=Budget(time.perf_counter()))


def test_an_unreachable_task_ends_at_its_time_limit_with_the_closest_design(
    hebi: Catalog,
) -> None:
    """The seam 2.5 m away: no design; the search ends within the contract's tolerance
    of a 3 s limit, says the time limit ended it, and names the closest partial design
    with its evaluation."""
    prepared = prepare(parse_task(far_seam()), hebi)
    started = time.perf_counter()
    result = search(prepared, hebi, SearchOptions(time_limit_s=3.0))
    took = time.perf_counter() - started
    assert took <= 3.0 + _tolerance_s(3.0)
    assert (result.status, result.ended_by) == (SearchStatus.NOT_FOUND, EndCause.TIME_LIMIT)
    assert result.closest is not None and result.evaluation is not None


@pytest.mark.slow
def test_progress_is_reported_at_least_once_a_second_throughout(hebi: Catalog) -> None:
    prepared = prepare(parse_task(far_seam()), hebi)
    times: list[float] = []

    def watch(_: SearchProgress) -> bool:
        times.append(time.perf_counter())
        return False

    started = time.perf_counter()
    search(prepared, hebi, SearchOptions(time_limit_s=4.0), watch)
    gaps = [b - a for a, b in zip([started, *times], times, strict=False)]
    assert max(gaps) <= 1.0


def test_a_stop_asked_mid_search_ends_it_within_two_seconds(hebi: Catalog) -> None:
    prepared = prepare(parse_task(far_seam()), hebi)
    asked: list[float] = []

    def stop_after_a_second(p: SearchProgress) -> bool:
        if p.elapsed_s >= 1.0 and not asked:
            asked.append(time.perf_counter())
        return bool(asked)

    result = search(prepared, hebi, SearchOptions(time_limit_s=60.0), stop_after_a_second)
    assert time.perf_counter() - asked[0] <= 2.0
    assert (result.status, result.ended_by) == (SearchStatus.CANCELLED, EndCause.CANCELLED)


def test_lower_bounds_reported_mid_expansion_never_pass_the_optimum(hebi: Catalog) -> None:
    """Progress reported from inside expansions and thorough scores (nodes out of the
    open set) still bounds the optimum from below."""
    task = json.loads((ROOT / "bench" / "tasks" / "kit-3dof.json").read_text())
    prepared = prepare(parse_task(task), hebi)
    bounds: list[float] = []

    def watch(p: SearchProgress) -> bool:
        bounds.append(p.lower_bound)
        return False

    result = search(prepared, hebi, SearchOptions(progress_interval_s=0.0), watch)
    assert result.status == SearchStatus.OPTIMAL
    assert max(bounds) <= result.cost + 1e-9


def test_a_closest_design_out_of_time_is_still_checked_at_every_frame_of_a_short_task(
    hebi: Catalog,
) -> None:
    """The closest design's final evaluation does not fit (the deadline has passed): the
    evaluation it falls back on still has every one of the task's 5 frames (a frame in
    four would say 2 of them, and the page would show the missed ones wrongly)."""
    from core.search.assembly import Finishing, closest_evaluation
    from core.search.tree import DesignTree, TreeLimits

    task = parse_task(
        {
            "end_effector": "welding-torch",
            "trajectories": [
                {
                    "name": "far",
                    "samples": 5,
                    "frames": [{"xyz": [3, 0, 0.1]}, {"xyz": [3, 0.2, 0.1]}],
                }
            ],
        }
    )
    prepared = prepare(task, hebi)
    options = SearchOptions()
    tree = DesignTree(
        hebi, prepared.end_effector, TreeLimits(options.max_dof, options.max_parts, 2)
    )
    how = Finishing(
        prepared, options.goal, options.quick, 0.0, 16, tree, Budget(time.perf_counter() - 1)
    )
    closest = Design.of(["base-plate", "X5-4", "link-325-0"])
    evaluation = closest_evaluation(closest, how)
    assert evaluation is not None
    assert [len(t.frames) for t in evaluation.trajectories] == [5]
