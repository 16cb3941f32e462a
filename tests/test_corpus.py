"""The corpus of real outlines (``tests/corpus/``, see docs/corpus.md), end to end.

Every file of the corpus is read by its own reader, and every region of it, by each of the
two methods (:data:`METHODS`: medial axis and offset curves), must give singularities that add
up to eq. (1) and a valid all-quad mesh: no inverted element, and the interior valences add up
to N_R (eq. 1 again, on the mesh). Test ids are ``case-method``: ``glyph_A.json-ma``,
``glyph_percent.json#2-offset`` (``#k`` is the region of a file holding several).

Every region must mesh by both methods. The pairs that only the fallback decomposition
meshes (the method's own layouts all fail) are in :data:`NEEDS_FALLBACK`, keyed by ``(case,
method)`` and edited by hand: a pair that needs the fallback and is not listed fails, and so
does a listed pair that meshes without it (take it out then, and update docs/corpus.md).
The reason says the stage that fails (``singularities``, ``layout`` or ``mesh``) and the
start of its message. Never regenerate the dict from a run.

The element size is the domain's diagonal / :data:`DIVISOR`, coarse enough for the whole
corpus to run in a minute or two; ``(case, method)`` pairs heavier than a few seconds are in
:data:`SLOW` and marked ``slow``. Regenerate the data with ``tests/corpus/make_corpus.py``;
``--report`` prints the table (and ``--update`` writes it into docs/corpus.md).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import quadblock
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularities import locate_singularities

CORPUS = Path(__file__).parent / "corpus"
MANIFEST: dict[str, dict] = json.loads((CORPUS / "manifest.json").read_text())
#: Element size = diagonal / DIVISOR.
DIVISOR = 30.0
#: Every region is meshed by each of these (``quadblock.mesh(..., method=...)``).
METHODS = ("ma", "offset")

#: ``(case, method)`` pairs (case: ``file`` or ``file#region``) that only the fallback
#: decomposition meshes today: the stage whose attempts fail and the start of the message.
#: Edited by hand. Pairs whose pipeline takes more than about 3 s on a 2-core machine are in
#: SLOW.
NEEDS_FALLBACK: dict[tuple[str, str], str] = {
    # part_keyhole_plate.dxf by ma meshes by its own layout again since an orbit round a hole
    # takes the arm of the first singularity it passes about as closely as the closest
    # (tests/test_layout_repair.py): it was "layout: interval assignment is infeasible: ...
    # blocks 8, 9, 10, 11".
}
SLOW: set[tuple[str, str]] = {
    ("part_keyhole_plate.dxf", "ma"),
}


def _cases() -> list[tuple[str, int, str]]:
    cases = []
    for name in sorted(MANIFEST):
        regions = len(MANIFEST[name]["loops"])
        for k in range(1, regions + 1):
            cases.append((name, k, name if regions == 1 else f"{name}#{k}"))
    return cases


CASES = _cases()


def _params(stages: tuple[str, ...] | None = None) -> list:
    """Every (case, method) as a pytest param with id ``case-method``.

    The SLOW pairs are marked ``slow`` in the full-pipeline test (``stages`` None) only.
    """
    params = []
    for name, region, case in CASES:
        for method in METHODS:
            marks = []
            if (case, method) in SLOW and stages is None:
                marks.append(pytest.mark.slow)
            params.append(pytest.param(name, region, method, id=f"{case}-{method}", marks=marks))
    return params


def _domain(name: str, region: int):
    return quadblock.read(CORPUS / name)[region - 1]


def _size(domain) -> float:
    return domain.tolerance.diagonal / DIVISOR


def test_manifest_lists_every_file():
    on_disk = {p.name for p in CORPUS.iterdir() if p.suffix in {".json", ".svg", ".dxf"}} - {
        "manifest.json"
    }
    assert on_disk == set(MANIFEST)


def test_known_failures_and_slow_name_real_cases():
    pairs = {(case, method) for _, _, case in CASES for method in METHODS}
    assert set(NEEDS_FALLBACK) <= pairs
    assert SLOW <= pairs
    stages = {reason.split(":", 1)[0] for reason in NEEDS_FALLBACK.values()}
    assert stages <= {"singularities", "layout", "mesh"}
    # Every slow pair is a param of test_mesh, with its mark.
    params = {p.id: p for p in _params()}
    for case, method in SLOW:
        marks = {m.name for m in params[f"{case}-{method}"].marks}
        assert "slow" in marks


def test_corpus_is_small():
    assert sum(p.stat().st_size for p in CORPUS.iterdir()) < 2_000_000


@pytest.mark.parametrize("name", sorted(MANIFEST))
def test_read(name):
    """The reader gives the regions, loops and areas the file was written with, each valid.

    The manifest's areas come from make_corpus.py's own sampling of the data (shapely, and
    ezdxf's flattening for DXF), not from quadblock.
    """
    domains = quadblock.read(CORPUS / name)
    assert sorted(len(d.loops) for d in domains) == sorted(MANIFEST[name]["loops"])
    areas = sorted(d.area for d in domains)
    assert areas == pytest.approx(sorted(MANIFEST[name]["areas"]), rel=1e-4)
    for d in domains:
        assert d.chi == 2 - len(d.loops)
        assert d.area > 0
        assert d.outer.signed_area > 0
        assert all(h.signed_area < 0 for h in d.holes)
        assert d.polygon().is_valid


@pytest.mark.parametrize(("name", "region", "method"), _params(stages=("singularities",)))
def test_singularities_sum_to_n_r(name, region, method):
    domain = _domain(name, region)
    found = locate_singularities(domain, method, size=_size(domain))
    assert found.index_sum == domain.n_r
    assert all(s.index in (-1, 1) for s in found)


@pytest.mark.parametrize(("name", "region", "method"), _params())
def test_mesh(name, region, method):
    domain = _domain(name, region)
    result = quadblock.mesh(domain, method=method, size=_size(domain))
    case = name if len(MANIFEST[name]["loops"]) == 1 else f"{name}#{region}"
    notes = " | ".join(result.layout.notes)
    assert result.report()["fallback"] == ((case, method) in NEEDS_FALLBACK), notes
    q = result.quality
    assert result.quads.shape[1] == 4 and len(result.quads) > 0
    assert q.summary()["inverted"] == 0
    assert int((q.valence[q.interior] - 4).sum()) == domain.n_r
    assert len(np.unique(result.block_ids)) == len(result.layout.blocks)


def test_quadblock_mesh_stays_callable():
    """Found by the corpus: the first call of quadblock.mesh imported the quadblock.mesh
    subpackage, which bound the name quadblock.mesh to the module (now quadblock.meshing)."""
    (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    for _ in range(2):
        assert callable(quadblock.mesh)
        quadblock.mesh(square, size=0.5)
