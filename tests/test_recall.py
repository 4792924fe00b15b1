"""The acceptance test admits designs that can do their task: the recall generator, the
thorough score, recovery in the evaluator, and what "proven optimal" now means."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from bench.recall import feasible_cases, independent_check, judge
from core.errors import InvalidOptions
from core.evaluation.solve import evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.serial import to_json
from core.search import SearchOptions, SearchStatus, acceptance, scoring, search
from core.search.acceptance import Stage
from core.search.scoring import ThoroughSettings

# the acceptance test before the thorough score and relaxed lengths: the quick score alone
QUICK_ONLY = dataclasses.replace(SearchOptions(), thorough=None, relax_lengths=False)


def test_the_recall_generator_is_deterministic_per_seed(hebi: Catalog) -> None:
    """The same seed gives the same designs, joint paths and tasks; another seed others."""
    first = feasible_cases(hebi, 4, 7, 3)
    again = feasible_cases(hebi, 4, 7, 3)
    other = feasible_cases(hebi, 4, 8, 3)
    assert [c.design for c in first] == [c.design for c in again]
    assert all(np.array_equal(a.path_rad, b.path_rad) for a, b in zip(first, again, strict=True))
    assert [c.task for c in first] == [c.task for c in again]
    assert [c.design for c in first] != [c.design for c in other]


def test_a_generated_task_is_done_by_its_own_joint_path(hebi: Catalog) -> None:
    """Each case's design, started on its construction path, passes the evaluation."""
    for case in feasible_cases(hebi, 5, 2, 3, obstacles=True):
        prepared = prepare(case.task, hebi)
        assert len(prepared.task.obstacles) == 1
        assert independent_check(case.design, prepared, ((case.path_rad[0],),))


@pytest.mark.parametrize(("joints", "index"), [(3, 4), (3, 8), (4, 3), (4, 10)])
def test_a_design_the_quick_score_turned_away_is_admitted(
    hebi: Catalog, joints: int, index: int
) -> None:
    """Turned away by the quick score alone (its first-frame starts miss the branch that
    follows the path), admitted by today's test, and the admitted design checks out."""
    case = feasible_cases(hebi, joints, 5, 12)[index]
    before = judge(case, hebi, QUICK_ONLY)
    now = judge(case, hebi)
    assert (before.stage, now.stage, now.precise) == (Stage.SCORE, Stage.ADMITTED, True)


@pytest.mark.slow
def test_the_search_no_longer_proves_a_costlier_design_optimal(hebi: Catalog) -> None:
    """A 3-joint design of 6 parts does the task; with the quick score alone the search
    "proved" an 8-part design optimal; now it returns one of 6, proven."""
    case = feasible_cases(hebi, 3, 5, 12)[8]
    assert len(case.design) - 1 == 6  # parts after the base: the count objective
    before = search(case.task, hebi, dataclasses.replace(QUICK_ONLY, time_limit_s=60))
    now = search(case.task, hebi, SearchOptions(time_limit_s=60))
    assert (before.status, before.cost) == (SearchStatus.OPTIMAL, 8.0)
    assert (now.status, now.cost) == (SearchStatus.OPTIMAL, 6.0)
    assert now.evaluation is not None and now.evaluation.ok


def test_the_result_says_which_acceptance_proved_it(hebi: Catalog) -> None:
    """The summary carries the acceptance settings: quick, thorough and goal stages."""
    case = feasible_cases(hebi, 3, 5, 12)[4]
    summary = to_json(search(case.task, hebi, SearchOptions(time_limit_s=30)).summary())
    acceptance = summary["acceptance"]
    assert acceptance["thorough_score"]["starts"] == ThoroughSettings().starts
    assert acceptance["quick_score"] == {"frame_stride": 4, "max_frames": 24, "starts": 2}
    assert acceptance["goal_evaluation"]["collisions"] is True
    quick_only = search(case.task, hebi, dataclasses.replace(QUICK_ONLY, time_limit_s=30))
    assert to_json(quick_only.summary())["acceptance"]["thorough_score"] is None


@pytest.mark.slow
def test_an_evaluation_in_contact_is_run_again_from_more_starts(
    hebi: Catalog, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A 6-joint design by an obstacle: every branch the goal evaluation follows from the
    thorough score's branches and its own starts hits the ball (turned away in contact
    when the retry adds no starts); from 64 starts a branch runs clear, and the design
    is admitted and checks out."""
    case = feasible_cases(hebi, 6, 0, 28, True)[27]  # (made in order: the 28th of any count)
    with monkeypatch.context() as m:
        m.setattr(acceptance, "CONTACT_RETRY_STARTS", 0)
        m.setattr(acceptance, "CONTACT_RETRY_BRANCHES", 0)
        without = judge(case, hebi)
    verdict = judge(case, hebi)
    assert (without.stage, without.cause) == (Stage.EVALUATION, "contact")
    assert (verdict.stage, verdict.precise) == (Stage.ADMITTED, True)


@pytest.mark.slow
def test_recovery_that_loses_a_frame_tries_it_through_twice_as_many_substeps(
    hebi: Catalog, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A 6-joint design whose thorough score loses its branches at a frame through 2
    interpolated poses holds one there through 4, and is admitted and checks out."""
    held: list[int] = []
    to_frame = scoring._to_frame

    def watched(*args: Any) -> Any:
        ok, q = to_frame(*args)
        held.extend([args[-1]] * int(ok.sum()))
        return ok, q

    monkeypatch.setattr(scoring, "_to_frame", watched)
    case = feasible_cases(hebi, 6, 1, 43)[42]  # (made in order: the 43rd of any count)
    verdict = judge(case, hebi)
    assert (verdict.stage, verdict.precise) == (Stage.ADMITTED, True)
    assert 2 in held


@pytest.mark.parametrize("index", [6, 11])
def test_recovery_follows_a_branch_the_direct_step_loses(hebi: Catalog, index: int) -> None:
    """Without recovery the evaluator loses the path between two frames; solving through
    interpolated poses keeps it."""
    case = feasible_cases(hebi, 6, 5, 12)[index]
    prepared = prepare(case.task, hebi)
    goal = dataclasses.replace(SearchOptions().goal, dynamics=None)
    without = evaluate(case.design, prepared, dataclasses.replace(goal, recovery_substeps=1))
    assert (without.ok, evaluate(case.design, prepared, goal).ok) == (False, True)


def test_bad_thorough_settings_name_the_field() -> None:
    """A screen of no starts, or more screened starts than starts, is refused by name."""
    with pytest.raises(InvalidOptions) as caught:
        ThoroughSettings(screen_starts=0)
    assert [p.field for p in caught.value.problems] == ["options.thorough.screen_starts"]
    with pytest.raises(InvalidOptions) as caught:
        ThoroughSettings(starts=8, screen_starts=12)
    assert [p.field for p in caught.value.problems] == ["options.thorough.starts"]
