"""The reach bound (`core.kinematics.reach`): it never turns away a frame a chain reaches,
and it does turn away frames beyond the wrist's reach."""

from __future__ import annotations

import numpy as np
import pytest

from core.kinematics.batch_ik import ChainArrays, chain_transforms, forward, stack_chains
from core.kinematics.reach import within_reach
from core.model.catalog import Catalog
from core.model.transforms import rot_x, rot_z
from tests.helpers import KITS, kit


def _chains(hebi: Catalog, base: np.ndarray, relaxed: bool = False) -> list[ChainArrays]:
    """The kits' chains; ``relaxed``: their links sliding over their families' lengths."""
    sliding = hebi.sliding_families(True) if relaxed else None
    chains = []
    for name in KITS:
        design = kit(name, hebi)
        parts = list(zip(design.parts(hebi), design.chain, strict=True))
        chains.append(chain_transforms(parts, base, sliding))
    return chains


@pytest.mark.parametrize(("free_axis", "relaxed"), [(None, False), ("z", False), ("x", True)])
def test_every_frame_a_chain_reaches_is_within_its_bound(
    hebi: Catalog, free_axis: str | None, relaxed: bool
) -> None:
    """Kit chains (their links also sliding over their families' lengths) on a base
    turned and raised, at 200 random joint values within limits each: the tcp frames
    they reach, and the same frames moved by up to the tolerance, all pass."""
    rng = np.random.default_rng(7)
    base = np.eye(4)
    base[:3, :3] = rot_z(0.7) @ rot_x(0.2)
    base[:3, 3] = (0.3, -0.2, 0.5)
    tolerance = (0.01, 0.1, free_axis)
    for chain in _chains(hebi, base, relaxed):
        n = len(chain.lower_rad)
        low = np.where(np.isfinite(chain.lower_rad), chain.lower_rad, -np.pi)
        high = np.where(np.isfinite(chain.upper_rad), chain.upper_rad, np.pi)
        q = rng.uniform(low, high, (200, n))
        stacked = stack_chains([chain] * 200)
        tool, _, _ = forward(stacked, q)
        moved = tool.copy()
        moved[:, :3, 3] += rng.normal(size=(200, 3)) * 0.005  # within 1 cm
        moved[:, :3, :3] = moved[:, :3, :3] @ rot_x(0.09)  # within 0.1 rad
        frames = np.concatenate([tool, moved])
        ok = within_reach(stack_chains([chain]), frames, tolerance)
        assert ok.all()


def _turning(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation taking unit vector ``a`` to unit vector ``b`` (not opposite)."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + k + k @ k * ((1 - c) / s**2)


def test_a_frame_whose_wrist_is_beyond_the_links_is_turned_away(hebi: Catalog) -> None:
    """Kit A-2085-03: a frame 2 m out is beyond reach, one by the base within it; and a
    frame whose tcp is within the links' and tool's length of joint 1 (the plain distance
    bound passes it) but whose tool points at the base, so that its wrist lies beyond
    the links, is turned away; the same point with the tool pointing outward is not."""
    (chain,) = [stack_chains([c]) for c in _chains(hebi, np.eye(4))[:1]]
    fixed = chain.fixed[0]
    n = len(chain.lower_rad[0])
    links = float(np.linalg.norm(fixed[1:n, :3, 3], axis=1).sum())
    v = fixed[n, :3, :3].T @ fixed[n, :3, 3]
    out = np.array([1.0, 0.0, 0.0])
    o_1 = fixed[0, :3, 3]
    frames = np.repeat(np.eye(4)[None], 4, axis=0)
    frames[0, :3, 3] = o_1 + 2.0 * out
    frames[1, :3, 3] = o_1 + 0.1 * out
    for k, direction in ((2, -out), (3, out)):  # wrist = tcp - R* v: beyond it, then before
        frames[k, :3, :3] = _turning(v / np.linalg.norm(v), direction)
        frames[k, :3, 3] = o_1 + (links + 0.5 * float(np.linalg.norm(v))) * out
    ok = within_reach(chain, frames, (0.002, 0.02, None))
    assert ok.tolist() == [[False, True, False, True]]
