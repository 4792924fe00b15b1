"""A* (focal) synthesis of the cheapest design that does a task."""

from core.search.astar import search
from core.search.options import SearchOptions
from core.search.result import SearchNode, SearchProgress, SearchResult, SearchStatus

__all__ = [
    "SearchNode",
    "SearchOptions",
    "SearchProgress",
    "SearchResult",
    "SearchStatus",
    "search",
]
