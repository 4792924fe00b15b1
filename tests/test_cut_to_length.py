"""Links cut to length: the catalog rule that derives a cut, the catalog that extends
another, the search that keeps the length its IK chose, and the package that says it."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from core.errors import InvalidCatalog, InvalidDesign, InvalidOptions, UnknownPart
from core.evaluation.solve import evaluate
from core.export.package import bill_of_materials, write_package
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog, get_catalog, load_catalog
from core.model.design import Design
from core.model.objective import part_cost
from core.model.parts import Part, cut_id
from core.model.task import Task, parse_task
from core.search import SearchOptions, SearchStatus, search
from core.search.acceptance import Stage, acceptance_test
from parts_catalog import CATALOGS_DIR
from parts_catalog.generate import LINK_TWISTS
from tests.helpers import ENLARGED, ROOT, brute_force_cost, rods_task, tiny_with_rods
from tests.oracles.hebi_compare import part_differences
from tests.oracles.hebi_runner import run_hebi

TWISTS = [tag for tag, _, _ in LINK_TWISTS]


@pytest.fixture(scope="module")
def cut() -> Catalog:
    return get_catalog("hebi-x-cut")


@pytest.fixture(scope="module")
def tiny_rods(tmp_path_factory: pytest.TempPathFactory) -> Catalog:
    return tiny_with_rods(tmp_path_factory.mktemp("tiny-rods"))


@pytest.fixture(scope="module")
def tiny_cut(tmp_path_factory: pytest.TempPathFactory) -> Catalog:
    """tiny with its two rods replaced by one cut from 0.125 to 0.425 m, priced and
    weighed as `tiny_with_rods`'s five rods (2.5 at 0.125 m, 1 per 0.15 m; 1 kg/m)."""
    root = tmp_path_factory.mktemp("tiny-cut")
    shutil.copytree(CATALOGS_DIR / "tiny", root, dirs_exist_ok=True)
    data = json.loads((root / "parts.json").read_text())
    rod = next(p for p in data["parts"] if p["id"] == "rod-200")
    data["parts"] = [p for p in data["parts"] if p["id"] not in ("rod-200", "rod-350")]
    rod.update(id="rod-cut", price=2.5, mass_kg=0.125)
    rod["output"]["pose"]["xyz"] = [0.125, 0, 0]
    rod["geometry"][0]["cylinder"]["length"] = 0.125 - 0.06
    rod["geometry"][0]["pose"]["xyz"] = [0.125 / 2, 0, 0]
    rod["cut_to_length"] = {
        "extension_range_m": [0.125, 0.425],
        "price_per_m": 1 / 0.15,
        "mass_per_m": 1.0,
    }
    data["parts"].append(rod)
    (root / "parts.json").write_text(json.dumps(data))
    (root / "catalog.json").write_text(json.dumps({"name": "tiny-cut"}))
    return load_catalog(root)


def _figures(part: Part) -> list[float]:
    """Every number of a link that the cut rule derives, in one list."""
    assert part.output is not None and part.hrdf is not None
    out = [part.price, part.inertial.mass_kg, *part.inertial.com_m, *part.inertial.inertia_kgm2]
    out += [*part.output.pose.xyz_m, *part.output.pose.quat_xyzw, part.hrdf.extension_m or 0.0]
    for g in part.geometry:
        out += [*g.pose.xyz_m, *g.pose.quat_xyzw, *vars_of(g.shape)]
    return out


def vars_of(shape: object) -> list[float]:
    return [float(getattr(shape, f)) for f in shape.__slots__]  # type: ignore[attr-defined]


@pytest.mark.parametrize("twist", TWISTS)
@pytest.mark.parametrize("extension_mm", [150, 250, 325, 400, 500])
def test_a_cut_link_equals_the_link_hebi_lists_at_that_length(
    cut: Catalog, hebi: Catalog, twist: str, extension_mm: int
) -> None:
    """Each of hebi-x's 20 links equals the cut link of its twist cut to its extension:
    price, mass, centre of mass, inertia, output frame, HRDF extension and shapes (1e-12)."""
    made = cut.part(cut_id(f"link-cut-{twist}", extension_mm))
    listed = hebi.part(f"link-{extension_mm}-{twist}")
    np.testing.assert_allclose(_figures(made), _figures(listed), atol=1e-12)
    assert made.cut_to_m == extension_mm / 1000


def test_cut_links_at_odd_lengths_agree_with_hebis_sdk(cut: Catalog) -> None:
    """Cuts at 0.137 and 0.583 m of each twist: output frame, mass and centre of mass
    equal those HEBI's SDK gives its link of that extension (1e-6)."""
    parts = [cut.part(cut_id(f"link-cut-{t}", mm)) for t in TWISTS for mm in (137, 583)]
    rows = part_differences(cut, parts)
    assert {r.subject for r in rows} == {p.id for p in parts}
    assert [f"{r.subject} {r.figure}" for r in rows if r.value > 1e-6] == []


def test_a_cut_outside_the_range_names_the_field(cut: Catalog) -> None:
    """A cut to 700 mm of a link cut from 100 to 600 mm is refused in the field asked."""
    with pytest.raises(InvalidDesign) as err:
        cut.part("link-cut-0@700mm", "parts.2.part")
    assert [str(p) for p in err.value.problems] == [
        "parts.2.part: 'link-cut-0' is cut from 100 to 600 mm, not to 700 mm"
    ]


@pytest.mark.parametrize(
    "part_id",
    [
        "link-cut-0@0.3m",
        "X5-1@300mm",
        "link-cut-9@300mm",
        "link-cut-0@0300mm",
        "link-cut-0@+300mm",
        "link-cut-0@" + "3" * 4400 + "mm",
    ],
)
def test_a_malformed_cut_is_an_unknown_part(cut: Catalog, part_id: str) -> None:
    """A length not in whole mm, a cut of a part not cut to length, an unknown link, a
    length written with a leading zero or a sign (each cut has one id: the cache of cuts
    cannot be grown by spellings) or of thousands of digits."""
    with pytest.raises(UnknownPart):
        cut.part(part_id)


def test_the_cut_catalog_extends_hebi_x_with_its_own_links(cut: Catalog, hebi: Catalog) -> None:
    """hebi-x-cut has hebi-x's parts but links, and four links cut to length."""
    own = {p.id for p in cut}
    assert own - set(hebi.parts) == {f"link-cut-{t}" for t in TWISTS}
    assert set(hebi.parts) - own == {p.id for p in hebi if p.kind == "link"}
    torch = cut.part("welding-torch")  # its mesh resolves in hebi-x's directory
    assert torch.geometry == hebi.part("welding-torch").geometry


def test_a_catalog_extending_itself_or_nothing_is_refused(tmp_path: Path) -> None:
    """``extends`` naming the catalog itself, or no catalog, is a problem in
    catalog.json:extends."""
    for name, extends in (("self", "."), ("none", "no-such-catalog")):
        root = tmp_path / name
        root.mkdir()
        (root / "catalog.json").write_text(json.dumps({"name": name, "extends": extends}))
        with pytest.raises(InvalidCatalog) as err:
            load_catalog(root)
        assert err.value.problems[0].field == "catalog.json:extends"


@pytest.mark.parametrize(
    ("change", "problem"),
    [
        ({"kind": "bracket", "hrdf": None}, "cut_to_length goes with kind 'link' only"),
        ({"cut_to_length": {"extension_range_m": [0.1, 0.6005]}}, "give whole millimetres"),
        ({"hrdf": {"extension_m": 0.2}}, "must be the shortest cut 0.1"),
    ],
)
def test_a_bad_cut_entry_names_the_part_and_the_problem(
    tmp_path: Path, change: dict[str, object], problem: str
) -> None:
    """Cut-to-length on a bracket, a range not in millimetres, an HRDF extension other
    than the shortest cut: each an InvalidCatalog naming links.json and the part."""
    shutil.copytree(CATALOGS_DIR / "hebi-x-cut", tmp_path, dirs_exist_ok=True)
    (tmp_path / "catalog.json").write_text(
        json.dumps({"name": "c", "extends": str(CATALOGS_DIR / "hebi-x")})
    )
    data = json.loads((tmp_path / "links.json").read_text())
    entry = data["parts"][0]
    for key, value in change.items():
        if isinstance(value, dict):
            entry[key].update(value)
        else:
            entry[key] = value
    (tmp_path / "links.json").write_text(json.dumps(data))
    with pytest.raises(InvalidCatalog) as err:
        load_catalog(tmp_path)
    (found,) = err.value.problems
    assert found.field.startswith("links.json:part link-cut-0") and problem in found.problem


def test_candidates_are_the_ik_length_and_a_grid_across_the_range(cut: Catalog) -> None:
    """A slide of 0.2337 m beyond the 0.1 m shortest cut: the 334 mm cut and five
    evenly across 100 to 600 mm, shortest first, each with its extension beyond 100 mm."""
    family = cut.link_families["link-cut-90"]
    assert family.cut_m == (0.1, 0.6) and family.range_m == pytest.approx(0.5)
    tried = family.candidates(0.2337)
    assert tried.members == tuple(
        cut_id("link-cut-90", mm) for mm in (100, 225, 334, 350, 475, 600)
    )
    assert tried.extensions_m == pytest.approx((0.0, 0.125, 0.234, 0.25, 0.375, 0.5))


@pytest.mark.parametrize("objective", ["count", "price"])
def test_a_cut_rod_does_at_least_as_well_as_five_listed_rods(
    tiny_cut: Catalog, tiny_rods: Catalog, objective: str
) -> None:
    """On tiny, one rod cut from 0.125 to 0.425 m (whose grid holds the five lengths of
    `tiny_with_rods`) proves a design no dearer than brute force over the five rods."""
    chain = ["tbase", "J1", "elbow", "J1", "rod-275", "J1", "tip"]
    listed = brute_force_cost(rods_task(tiny_rods, chain, objective), ENLARGED)
    prepared = prepare(rods_task(tiny_rods, chain, objective).task, tiny_cut)
    result = search(prepared, tiny_cut, ENLARGED)
    assert result.status == SearchStatus.OPTIMAL and math.isfinite(listed)
    assert result.cost <= listed + 1e-9
    assert result.design is not None
    costs = [part_cost(p, prepared.task.objective) for p in result.design.parts(tiny_cut)]
    assert result.cost == pytest.approx(sum(costs[1:]))


def _kit3_task() -> Task:
    """The bench's kit-3dof task: 24 frames of kit A-2085-03's motion."""
    return parse_task(json.loads((ROOT / "bench" / "tasks" / "kit-3dof.json").read_text()))


def test_the_search_proves_kit_3_with_a_cut_link_its_acceptance_test_admits(
    cut: Catalog,
) -> None:
    """Kit A-2085-03's motion on hebi-x-cut: proven optimal at the kit's six parts, its
    link cut within range; the acceptance test, run alone, admits the design."""
    task = _kit3_task()
    result = search(task, cut, SearchOptions(time_limit_s=120))
    assert result.status == SearchStatus.OPTIMAL and result.cost == 6
    assert result.design is not None
    cuts = [p for p in result.design.parts(cut) if p.cut_to_m is not None]
    assert len(cuts) == 1 and 0.1 <= (cuts[0].cut_to_m or 0) <= 0.6
    assert result.acceptance.link_lengths == "relaxed"
    prepared = prepare(task, cut)
    options = SearchOptions()
    verdict = acceptance_test(
        result.design,
        prepared,
        options.quick,
        options.goal,
        options.thorough,
        lambda p: part_cost(cut.part(p), prepared.task.objective),
        True,
    )
    assert verdict.stage == Stage.ADMITTED


def test_cut_links_slide_when_each_listed_length_is_its_own_branch(cut: Catalog) -> None:
    """relax_lengths=False branches on listed lengths; a cut link still slides (its
    lengths cannot be listed): the kit-3 proof is the same."""
    task = _kit3_task()
    result = search(task, cut, SearchOptions(time_limit_s=120, relax_lengths=False))
    assert (result.status, result.cost) == (SearchStatus.OPTIMAL, 6)


def test_unbatched_scoring_of_a_cut_catalog_is_refused(cut: Catalog) -> None:
    """The unbatched scorer cannot slide a length: options.batched_scoring is named."""
    task = _kit3_task()
    with pytest.raises(InvalidOptions) as err:
        search(task, cut, SearchOptions(batched_scoring=False))
    assert [p.field for p in err.value.problems] == ["options.batched_scoring"]


def test_the_package_gives_the_length_to_cut(cut: Catalog, tmp_path: Path) -> None:
    """A design with a link cut to 0.237 m: its bill of materials and design.json give
    cut_to_m 0.237 and read back; check_urdf reads its URDF, MuJoCo loads its MJCF, and
    HEBI's SDK, loading its HRDF, puts the tcp where the URDF does (1e-6 m)."""
    task = _kit3_task()
    design = Design.of(
        ["base-plate", "X8-3", "X5LightRight", "X8-3", "link-cut-180@237mm", "X8-3", "gripper"]
    )
    written = write_package(
        tmp_path / "pkg", design, cut, task, evaluate(design, prepare(task, cut))
    )
    bom = bill_of_materials(design, cut)
    assert [(r["part"], r["cut_to_m"]) for r in bom if "cut_to_m" in r] == [
        ("link-cut-180@237mm", 0.237)
    ]
    doc = json.loads((written / "design.json").read_text())
    assert [p.get("cut_to_m") for p in doc["parts"] if p["kind"] == "link"] == [0.237]
    assert Design.from_json(doc["design"], cut) == design
    (urdf,) = (written / "urdf").glob("*.urdf")
    checked = subprocess.run(["check_urdf", str(urdf)], capture_output=True, text=True)
    assert checked.returncode == 0, checked.stderr
    (mjcf,) = (p for p in (written / "mjcf").glob("*.xml") if p.name != "scene.xml")
    assert mujoco.MjModel.from_xml_path(str(mjcf)).nq == 3
    (hrdf,) = (written / "hrdf").glob("*.hrdf")
    assert 'extension="0.237"' in hrdf.read_text()
    qs = np.random.default_rng(3).uniform(-2, 2, (4, 3))
    sdk = run_hebi([{"hrdf": hrdf.read_text(), "q": qs.tolist()}])["models"][0]
    assert sdk["error"] is None
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    for q, frames in zip(qs, sdk["frames"], strict=True):
        pin.framesForwardKinematics(model, data, q)
        tcp = data.oMf[model.getFrameId("tcp")].homogeneous
        np.testing.assert_allclose(frames["EndEffector"][0], tcp, atol=1e-6)
