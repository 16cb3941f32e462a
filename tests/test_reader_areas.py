"""Every bundled and corpus drawing that reads has the area an independent flattening gives
(issue 13, "How it is checked"): ezdxf's own paths for DXF, svgelements' samples under the
even-odd rule for SVG, each region built by shapely; within 1e-3."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from independent_areas import dxf_area, svg_evenodd_area
from quadblock.readers import read

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "corpus"
DRAWINGS = [
    *sorted([*CORPUS.glob("*.dxf"), *CORPUS.glob("*.svg")]),
    ROOT / "examples" / "bracket.dxf",
    ROOT / "examples" / "plate_with_hole.svg",
]


@pytest.mark.parametrize("path", DRAWINGS, ids=lambda p: p.name)
def test_a_drawing_reads_with_the_area_of_an_independent_flattening(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the plate's stroke note
        found = read(path)
    domains = found if isinstance(found, list | tuple) else [found]
    expected = dxf_area(path) if path.suffix == ".dxf" else svg_evenodd_area(path)
    assert sum(d.area for d in domains) == pytest.approx(expected, rel=1e-3)
