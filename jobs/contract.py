"""The job's contract, written once: what a job asks (`JobOptions`), where it is
(`JobStatus`) and what it ends with (`JobResult`). The API validates and serves these,
the worker reads the options and writes the result, the CLI reads them back."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pydantic import Field

from core.defaults import DEFAULT_TIME_LIMIT_S
from core.evaluation.result import Evaluation
from core.model.schema_types import Strict
from core.motion.results import MotionResult
from core.search.result import SearchResult, SearchSummary

if TYPE_CHECKING:
    from core.search.options import SearchOptions
from jobs.db import TERMINAL, JobStatus  # (the jobs table's status column)

__all__ = ["TERMINAL", "Closest", "JobOptions", "JobResult", "JobStatus"]


class JobOptions(Strict):
    """The search's options a job may set."""

    epsilon: float = Field(
        default=0.0,
        ge=0,
        le=10,
        allow_inf_nan=False,
        strict=True,
        description="accept up to (1 + ε) × the optimal cost",
    )
    time_limit: float = Field(
        default=DEFAULT_TIME_LIMIT_S,
        gt=0,
        le=86_400,
        allow_inf_nan=False,
        strict=True,
        description="s",
    )
    seed: int = Field(default=0, ge=0, le=2**31 - 1, strict=True)
    relax_lengths: bool = Field(
        default=True,
        strict=True,
        description="branch on families of links that differ only in length, each "
        "family's length free in the scoring IK (the default); false scores every link "
        "length as its own branch (see docs/search.md)",
    )

    def search_options(self, time_limit_s: float) -> SearchOptions:
        """The search's options, with ``time_limit_s`` (s: the job's limit less what the
        worker keeps for itself)."""
        from core.search.options import SearchOptions  # the engine: the worker's, not the API's

        return SearchOptions(
            epsilon=self.epsilon,
            time_limit_s=time_limit_s,
            seed=self.seed,
            relax_lengths=self.relax_lengths,
        )


@dataclass(frozen=True, slots=True)
class Closest:
    """Without a design: the closest partial design (in one line), its evaluation and
    its URDF (the arm as far as it goes, for a viewer; None in records from before)."""

    design: str
    evaluation: Evaluation
    urdf: str | None = None


class JobResult(SearchSummary):
    """What a finished job records of its search (the result column), for a design found
    or not: the search's figures (`SearchSummary`), the timed motion of the design (or
    of the closest one) and, without a design, the closest partial design with its
    evaluation."""

    motion: MotionResult | None = None
    design: str | None = Field(default=None, description="the design found, in one line")
    gap: float | None = Field(default=None, description="cost less the lower bound")
    ok: bool | None = Field(default=None, description="the final evaluation passed")
    closest: Closest | None = None

    @classmethod
    def of(cls, result: SearchResult, **more: Any) -> JobResult:
        """A search's result as a job records it; ``more``: the fields beyond the
        search's summary (the design, its gap, the closest design)."""
        motion = result.evaluation.motion if result.evaluation is not None else None
        summary = result.summary()
        fields = {name: getattr(summary, name) for name in SearchSummary.model_fields}
        return cls(**fields, motion=motion, **more)
