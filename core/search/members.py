"""Link-family members: the concrete designs a relaxed completion stands for.

With link lengths relaxed (`SearchOptions.relax_lengths`), the tree scores one design
per family of links that differ only in length, the family's length free in the IK. A
completion that passes so stands for every choice of member per family link; they are
ranked here, cheapest first and, among equal costs, nearest the lengths the IK slid to,
and made a chunk at a time (three links of a 24-length catalog stand for 13,824)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.kinematics.batch_ik import Array, ChainArrays
from core.model.catalog import Catalog, Connection, LinkFamily
from core.model.design import Design
from core.model.objective import part_cost
from core.model.task import Objective
from core.search.costs import COST_TOLERANCE, CostModel
from core.search.tree import DesignTree

MEMBER_BATCH = 64  # a relaxed completion's member designs scored together
SCREEN_BATCH = 4096  # and put to the reach bounds together (their cells searched once)
GREEDY_MEMBERS = 256  # quick-scored during the greedy dive; the rest wait for the proof
_MOST_CACHED = 100_000  # families whose member costs are kept
_MOST_COMBINATIONS = 1_000_000  # combinations kept (about 50 MB with three families)
Key = tuple[tuple[tuple[str, ...], ...], tuple[str, ...]]  # families' members, representatives


@dataclass(frozen=True, slots=True)
class Members:
    """The designs a relaxed completion (``design``, without its end effector; its
    chain ``tool``) stands for, ranked: their costs (objective units), the member of
    each family link (``picks``, indices into ``families``, at chain positions
    ``slots``) and its length beyond the family's shortest (``slides_m``, m)."""

    design: Design
    slots: tuple[int, ...]
    families: tuple[LinkFamily, ...]
    costs: Array
    picks: NDArray[np.intp]
    slides_m: Array
    tool: ChainArrays

    def designs(self, rows: NDArray[np.intp]) -> list[Design]:
        """The members of rank ``rows``."""
        designs = []
        for pick in self.picks[rows]:
            chain = list(self.design.chain)
            for k, i in enumerate(self.slots):
                chain[i] = Connection(self.families[k].members[pick[k]], chain[i].orientation_deg)
            designs.append(Design(tuple(chain)))
        return designs


class MemberRanking:
    """Ranks the members of relaxed completions in a tree, remembering each family's
    member costs."""

    def __init__(
        self, catalog: Catalog, objective: Objective, costs: CostModel, tree: DesignTree
    ) -> None:
        self.catalog = catalog
        self.objective = objective
        self.costs = costs
        self.tree = tree
        self._extra: dict[tuple[str, ...], Array] = {}  # by family members
        self._combinations: dict[Key, tuple[NDArray[np.intp], Array, Array]] = {}

    def extra_cost(self, family: LinkFamily, representative: str) -> Array:
        """Each member's cost above the cost of ``representative``, which stands for
        them in the tree: their cheapest's (objective units; a cut link's cheapest cut
        is its shortest, the part as listed)."""
        if family.members not in self._extra:
            if len(self._extra) > _MOST_CACHED:
                self._extra.clear()
            costs = [part_cost(self.catalog.part(p), self.objective) for p in family.members]
            self._extra[family.members] = np.array(costs) - self.costs.cost(representative)
        return self._extra[family.members]

    def combinations(
        self, families: tuple[LinkFamily, ...], representatives: tuple[str, ...]
    ) -> tuple[NDArray[np.intp], Array, Array]:
        """Every choice of a member per family (``representatives``: the parts standing
        for them in the tree), in odometer order: the members picked (combinations,
        families), their cost above the representatives' (objective units) and their
        lengths beyond the shortest's (m); remembered per families."""
        key = (tuple(f.members for f in families), representatives)
        if key not in self._combinations:
            if sum(len(c[1]) for c in self._combinations.values()) > _MOST_COMBINATIONS:
                self._combinations.clear()
            grid = np.meshgrid(*(np.arange(len(f.members)) for f in families), indexing="ij")
            picks = np.stack([g.ravel() for g in grid], axis=1)
            extra = sum(
                self.extra_cost(f, r)[picks[:, k]]
                for k, (f, r) in enumerate(zip(families, representatives, strict=True))
            )
            slides_m = np.stack(
                [np.array(f.extensions_m)[picks[:, k]] for k, f in enumerate(families)], axis=1
            )
            self._combinations[key] = (picks, np.asarray(extra, dtype=np.float64), slides_m)
        return self._combinations[key]

    def rank(
        self,
        design: Design,
        cost: float,
        tool: ChainArrays,
        first_q_rad: tuple[Array, ...],
        best_cost: float,
    ) -> Members:
        """The designs a relaxed completion (``design`` without its end effector, of cost
        ``cost``, chain ``tool``) stands for, cheapest first and, among equal costs,
        nearest the lengths its IK slid to at the first frames (``first_q_rad``; a link
        cut to length is tried at the cut nearest those and across its range:
        `LinkFamily.candidates`). Those no cheaper than ``best_cost`` (the incumbent's)
        are left out."""
        slots = tuple(i for i, c in enumerate(design.chain) if self.tree.family(c.part_id))
        relaxed = (self.tree.family(design.chain[i].part_id) for i in slots)
        slid = np.mean([q[tool.sliding] for q in first_q_rad], axis=0)
        families = tuple(f.candidates(float(s)) for f, s in zip(relaxed, slid, strict=True) if f)
        picks, extra, slides_m = self.combinations(
            families, tuple(design.chain[i].part_id for i in slots)
        )
        costs: Array = cost + extra
        keep = np.flatnonzero(costs < best_cost - COST_TOLERANCE)
        distance = np.abs(slides_m[keep] - slid).sum(axis=1)
        if np.ptp(extra) == 0.0:  # (one cost: nearest first, as the lexsort would)
            order = keep[np.argsort(distance, kind="stable")]
        else:
            order = keep[np.lexsort((distance, costs[keep]))]
        return Members(design, slots, families, costs[order], picks[order], slides_m[order], tool)
