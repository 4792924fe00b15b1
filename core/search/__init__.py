"""A* (focal) synthesis of the cheapest design that does a task.

The names below load on first use, so that importing a light module of the package
(`core.search.result`, the job contract's and the API's types) does not load the engine.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from core.search.astar import search as search
    from core.search.options import SearchOptions as SearchOptions
    from core.search.result import SearchNode as SearchNode
    from core.search.result import SearchProgress as SearchProgress
    from core.search.result import SearchResult as SearchResult
    from core.search.result import SearchStatus as SearchStatus

_WHERE = {
    "search": "core.search.astar",
    "SearchOptions": "core.search.options",
    "SearchNode": "core.search.result",
    "SearchProgress": "core.search.result",
    "SearchResult": "core.search.result",
    "SearchStatus": "core.search.result",
}
__all__ = [
    "SearchNode",
    "SearchOptions",
    "SearchProgress",
    "SearchResult",
    "SearchStatus",
    "search",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'core.search' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)
