"""`quadblock compare`: the paper's §8 comparison, with Gmsh's quad meshers as the peers.

The claims: every row is measured by our own quality code at (nearly) the MA mesh's element
count, or says why it is not there; Gmsh meshes the true curves; the command writes its table
and pictures and exits 0 when gmsh is missing.
"""

import contextlib
import io
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from quadblock import compare as cmp
from quadblock.cli.main import main
from quadblock.compare import compare
from quadblock.compare.matching import match_count
from quadblock.compare.occ import check_geometry, occ_geometry
from quadblock.errors import InternalError
from quadblock.geometry.build import build_domain
from quadblock.geometry.curves import (
    BezierCurve,
    BSplineCurve,
    CircularArc,
    EllipticalArc,
    LineSegment,
)
from quadblock.geometry.domain import Loop
from quadblock.gmsh_session import gmsh_model
from quadblock.quality import quad_quality
from quadblock.readers import read

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: Two bundled examples at coarse sizes (a few hundred quads: the whole module runs in seconds).
COARSE = {"fig27_plate_with_hole": 0.2, "fig10b_concave_near_vertex": 0.25}
MEASURES = (
    "scaled_jacobian_pct_above_0.95",
    "scaled_jacobian_pct_below_0.85",
    "scaled_jacobian_min",
    "scaled_jacobian_avg",
    "min_angle_min",
    "min_angle_avg",
    "aspect_ratio_avg",
    "aspect_ratio_max",
    "inverted",
)
PNG = b"\x89PNG\r\n\x1a\n"


def run_cli(argv) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(argv)
    return status, out.getvalue()


@pytest.fixture(scope="module")
def cli_runs(tmp_path_factory):
    """Each example through ``quadblock compare``: (status, output folder, printed JSON,
    the Comparison the command made)."""
    runs = {}
    made = []

    def kept(*args, **kwargs):
        made.append(compare(*args, **kwargs))
        return made[-1]

    with pytest.MonkeyPatch.context() as patch:
        # The command's own Comparison, so that no test needs a comparison of its own.
        patch.setattr(cmp, "compare", kept)
        for stem, size in COARSE.items():
            out = tmp_path_factory.mktemp(stem)
            argv = ["compare", str(EXAMPLES / f"{stem}.json"), "--size", str(size), "-o", str(out)]
            status, stdout = run_cli([*argv, "--json"])
            runs[stem] = (status, out, json.loads(stdout), made[-1])
    return runs


@pytest.fixture(scope="module")
def plate_comparison(cli_runs):
    pytest.importorskip("gmsh")
    return cli_runs["fig27_plate_with_hole"][3]


@pytest.fixture
def no_gmsh(monkeypatch):
    """``import gmsh`` fails, as on a machine without the [peers] extra."""
    monkeypatch.setitem(sys.modules, "gmsh", None)


@pytest.mark.parametrize("stem", list(COARSE))
def test_compare_writes_its_table_and_pictures(cli_runs, stem):
    status, out, printed, _ = cli_runs[stem]
    assert status == 0
    for name in ("meshes.png", "histograms.png"):
        assert (out / name).read_bytes().startswith(PNG)
    written = json.loads((out / "compare.json").read_text())
    assert written == printed
    assert [r["method"] for r in written["rows"]] == list(cmp.METHODS)
    assert written["machine"]["nproc"] >= 1 and written["machine"]["cpu"]
    ma = written["rows"][0]
    assert ma["status"] == "ok" and ma["inverted"] == 0 and ma["seconds"] > 0
    # The offset method is in the table whether or not it is written yet: measured, or saying
    # why not -- never a copy of the MA row.
    offset = written["rows"][1]
    assert offset["status"] == "ok" or offset["status"].startswith("unavailable: ")
    if offset["status"] != "ok":
        assert offset["elements"] is None and offset["scaled_jacobian_min"] is None


@pytest.mark.parametrize("stem", list(COARSE))
def test_peer_counts_are_matched_or_say_so(cli_runs, stem):
    pytest.importorskip("gmsh")
    _, _, data, _ = cli_runs[stem]
    reference = data["rows"][0]["elements"]
    for row in data["rows"][2:]:
        assert row["status"] == "ok", row["status"]
        off = abs(row["elements"] - reference) / reference
        assert off <= cmp.COUNT_TOLERANCE or any("% off after" in n for n in row["notes"])
        assert row["elements"] == row["quads"] + row["triangles"]
        assert 1 <= row["tries"] <= cmp.MAX_TRIES
        assert row["seconds"] > 0 and row["seconds_total"] >= row["seconds"]
        assert row["irregular_nodes"] == sum(c for v, c in row["valence"].items() if v != "4")


def test_peer_measures_are_recomputed_by_our_quality_code(plate_comparison):
    table = {row["method"]: row for row in plate_comparison.table()}
    for method in cmp.PEERS:
        result = plate_comparison.result(method)
        row = table[method]
        assert result.ok, result.status
        ours = quad_quality(result.points, result.quads).summary()
        for key in MEASURES:
            assert row[key] == pytest.approx(ours[key], rel=1e-12), key
        assert row["valence"] == {str(v): c for v, c in ours["valence"].items()}
        assert row["quads"] == len(result.quads) and row["triangles"] == len(result.triangles)
        # Gmsh meshed the true circle, not a polygon of it: every node at the hole is on it.
        radius = np.hypot(*(result.points - [1.5, 1.0]).T)
        at_hole = radius < 0.5 + 0.05
        assert at_hole.sum() >= 12
        np.testing.assert_allclose(radius[at_hole], 0.5, atol=1e-9)
    # The peers are not meshed once at h and left: their sizes were chosen for the count.
    assert plate_comparison.result("gmsh-quasi-structured").size != pytest.approx(
        plate_comparison.size
    )


def test_without_gmsh_the_peer_rows_say_what_to_install(no_gmsh, tmp_path):
    path = EXAMPLES / "fig27_plate_with_hole.json"
    status, stdout = run_cli(["compare", str(path), "--size", "0.25", "-o", str(tmp_path)])
    assert status == 0
    assert stdout.count("unavailable") >= 2 and "pip install 'quadblock[peers]'" in stdout
    rows = json.loads((tmp_path / "compare.json").read_text())["rows"]
    for row in rows[2:]:
        assert row["status"] == "unavailable: pip install 'quadblock[peers]'"
        assert row["elements"] is None
    assert rows[0]["status"] == "ok"
    assert (tmp_path / "meshes.png").read_bytes().startswith(PNG)


def test_a_failing_method_is_a_row_and_exit_status_1(no_gmsh, monkeypatch, tmp_path):
    import quadblock.layout as layout

    def broken(*args, **kwargs):
        raise InternalError("block layout: the face near (1, 1) has 3 corners")
        yield  # a generator, as block_layouts is

    monkeypatch.setattr(layout, "block_layouts", broken)
    path = EXAMPLES / "fig27_plate_with_hole.json"
    status, _ = run_cli(["compare", str(path), "--size", "0.25", "-o", str(tmp_path)])
    assert status == 1
    ma = json.loads((tmp_path / "compare.json").read_text())["rows"][0]
    assert ma["status"] == "failed: block layout: the face near (1, 1) has 3 corners"


def _fake_gmsh(count):
    def run(domain, method, size, timeout=cmp.GMSH_TIMEOUT):
        n = count(size)
        return cmp.PeerMesh(np.zeros((1, 2)), np.zeros((n, 4), int), np.zeros((0, 3)), 0.01, size)

    return run


def test_count_matching_converges_on_a_smooth_count():
    (domain,) = read(EXAMPLES / "fig27_plate_with_hole.json")
    fake = _fake_gmsh(lambda s: round(37.0 / s**2.3))
    row = match_count(domain, "gmsh-paving", 0.1, 1000, tolerance=0.02, timeout=10.0, run=fake)
    assert abs(row.elements - 1000) <= 20 and row.tries <= 4
    assert not any("off after" in n for n in row.notes)


def test_count_matching_says_when_the_count_jumps_over_the_target():
    (domain,) = read(EXAMPLES / "fig27_plate_with_hole.json")
    fake = _fake_gmsh(lambda s: 1100 if s < 0.1234 else 900)
    row = match_count(domain, "gmsh-paving", 0.1, 1000, tolerance=0.02, timeout=10.0, run=fake)
    assert row.elements in (900, 1100)
    assert any(n.startswith("count ") and "% off after" in n for n in row.notes)
    assert any("gave 1100 elements" in n and n.endswith("gave 900") for n in row.notes)


def every_curve_kind():
    """A domain bounded by a line, an elliptical arc, an unclamped rational B-spline, a Bézier,
    with a circular and an elliptical hole (one closed curve each)."""
    spline = BSplineCurve(
        3,
        np.arange(10.0),
        [[4.5, 1.0], [4.9, 1.8], [4.6, 2.6], [4.0, 3.0], [3.4, 3.2], [3.0, 3.1]],
        [1.0, 1.5, 0.8, 1.2, 1.0, 1.0],
    )
    start, end = spline.point(0.0), spline.point(1.0)
    outer = Loop(
        (
            LineSegment([0, 0], [4, 0]),
            EllipticalArc([4, 1], [0, -1], 0.5, 0.0, math.pi / 2),
            LineSegment([4.5, 1.0], start),
            spline,
            BezierCurve([end, [2.2, 3.8], [1.0, 2.6], [0, 3]]),
            LineSegment([0, 3], [0, 0]),
        )
    )
    holes = (
        Loop((CircularArc([1.2, 1.2], 0.4, 0.0, -2 * math.pi),)),
        Loop((EllipticalArc([2.8, 1.6], [0.5, 0.2], 0.5, 0.0, -2 * math.pi),)),
    )
    return build_domain(outer, holes)


@pytest.mark.parametrize("method", cmp.PEERS)
def test_gmsh_meshes_every_kind_of_curve_exactly(method):
    pytest.importorskip("gmsh")
    domain = every_curve_kind()
    # run_gmsh fails unless every Gmsh curve runs along the domain's curve (within 1e-6 of
    # the diagonal): the mesh exists only if the geometry is the true one.
    peer = cmp.run_gmsh(domain, method, 0.3)
    quality = quad_quality(peer.points, peer.quads)
    tri = peer.points[peer.triangles]
    a, b = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    tri_area = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()
    assert len(peer.quads) > 50 and quality.inverted.sum() == 0
    assert quality.signed_area.sum() + tri_area == pytest.approx(domain.area, rel=1e-2)


def test_gmsh_geometry_that_does_not_follow_the_curve_is_refused():
    gmsh = pytest.importorskip("gmsh")
    (domain,) = read(EXAMPLES / "fig27_plate_with_hole.json")
    with gmsh_model(gmsh, {"General.Terminal": 0}, prefix="test"):
        pieces = occ_geometry(gmsh, domain)
        tag, curve, t0, t1 = next(p for p in pieces if isinstance(p[1], CircularArc))
        wrong = CircularArc(curve.center, curve.radius * 1.01, curve.start_angle, curve.sweep)
        with pytest.raises(InternalError, match="off the domain's arc"):
            check_geometry(gmsh, [(tag, wrong, t0, t1)], domain.tolerance.chain)
