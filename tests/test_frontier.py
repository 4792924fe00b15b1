"""The open list's orders, and which one each search strategy uses."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.task import parse_task
from core.search import SearchOptions, search
from core.search.frontier import Frontier
from tests.helpers import fk_frames, smooth_motion, task_json


def _frontier() -> Frontier:
    f = Frontier()
    f.focal_ready = True
    # index, f, IK error, key
    for index, bound, score, key in [
        (0, 4.0, 0.3, 9.0),
        (1, 6.0, 0.1, 7.0),
        (2, 4.0, 0.2, 8.0),
        (3, 8.0, 0.05, 3.0),
    ]:
        f.push(index, bound, score, key)
    return f


def test_the_lowest_f_is_the_least_open_bound() -> None:
    """lowest_f is 4 while a node of f 4 is open, then 6, then inf."""
    f = _frontier()
    assert f.lowest_f() == 4.0
    f.close(0)
    f.close(2)
    assert f.lowest_f() == 6.0
    f.close(1)
    f.close(3)
    assert f.lowest_f() == float("inf")


def test_least_error_and_least_key_skip_closed_nodes() -> None:
    """By IK error: 3, then 1 once 3 is closed; by key: 3, then 1."""
    f = _frontier()
    f.close(3)
    assert f.least_error() == 1 and f.least_key() == 1


def test_focal_choice_takes_the_least_error_within_the_bound() -> None:
    """ε = 0: among f = 4, node 2 (error 0.2); ε = 0.5: among f ≤ 6, node 1."""
    assert _frontier().focal_choice(0.0) == 2
    assert _frontier().focal_choice(0.5) == 1


def test_nodes_wait_for_the_focal_queue_during_the_greedy_phase() -> None:
    """Pushed before start_focal, a node is chosen by focal only after it."""
    f = Frontier()
    f.push(0, 2.0, 0.5)
    assert f.focal_choice(0.0) is None
    f.start_focal()
    assert f.focal_choice(0.0) == 0


@pytest.mark.parametrize(
    ("strategy", "used", "unused"),
    [
        ("astar", {"focal_choice", "least_error"}, {"least_key"}),
        ("uniform", {"focal_choice"}, {"least_error", "least_key"}),
        ("weighted", {"least_key"}, {"focal_choice", "least_error"}),
        ("greedy", {"least_error"}, {"focal_choice", "least_key"}),
    ],
)
def test_each_strategy_selects_from_its_own_order(
    strategy: str, used: set[str], unused: set[str], tiny: Catalog, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The dispatch of selection: astar dives and focal, uniform focal only, the
    method's weighted order its key, greedy the IK error."""
    calls: set[str] = set()
    for name in ("focal_choice", "least_error", "least_key"):
        original = getattr(Frontier, name)

        def spy(self: Frontier, *args: Any, _name: str = name, _orig: Any = original) -> Any:
            calls.add(_name)
            return _orig(self, *args)

        monkeypatch.setattr(Frontier, name, spy)
    design = Design.of(["tbase", "J1", "elbow", "J1", "rod-200", "J1", "tip"])
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 12)
    prepared = prepare(parse_task(task_json("tip", fk_frames(design, tiny, qs))), tiny)
    search(
        prepared,
        tiny,
        SearchOptions(
            strategy=strategy, max_dof=3, max_parts=9, greedy_evaluations=5, max_expansions=40
        ),
    )
    assert used <= calls and not (unused & calls)
