"""blockMesh builds the blocks of a written blockMeshDict, and checkMesh passes the result.

Runs Debian's OpenFOAM (:mod:`openfoam_tools`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from openfoam_tools import foam_environment, foam_patches, run_foam
from quadblock.patches import layout_patch_types
from quadblock.quality import mesh_quality
from quadblock.writers.openfoam import EMPTY_PATCH, write_blockmeshdict
from writer_meshes import (
    annulus_case,
    curved_t_junction_case,
    quarter_annulus_case,
    square_2x2_case,
    t_junction_case,
)

pytestmark = pytest.mark.slow

THICKNESS = 0.1

CASES = {
    "square_2x2": square_2x2_case,
    "quarter_annulus": quarter_annulus_case,
    "t_junction": t_junction_case,
    "curved_t_junction": curved_t_junction_case,
    "annulus": annulus_case,
}

_FOAM_HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      {name};
}}
"""

CASE_FILES = {
    "controlDict": """application     blockMesh;
startFrom       startTime;
startTime       0;
stopAt          endTime;
endTime         1;
deltaT          1;
writeControl    timeStep;
writeInterval   1;
writeFormat     ascii;
writePrecision  17;
writeCompression off;
timeFormat      general;
timePrecision   6;
runTimeModifiable false;
""",
    "fvSchemes": """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { default none; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""",
    "fvSolution": """solvers
{
}
""",
}


@pytest.fixture(scope="module")
def foam_env():
    return foam_environment()


def _make_case(folder: Path, case) -> Path:
    system = folder / "system"
    system.mkdir(parents=True)
    for name, body in CASE_FILES.items():
        (system / name).write_text(_FOAM_HEADER.format(name=name) + body)
    write_blockmeshdict(system / "blockMeshDict", case.layout, case.intervals, THICKNESS)
    return folder


def _points(points_file: Path) -> np.ndarray:
    number = r"[-+0-9.eE]+"
    found = re.findall(rf"\(({number}) ({number}) ({number})\)", points_file.read_text())
    return np.array(found, dtype=float)


@pytest.mark.parametrize("name", sorted(CASES))
def test_blockmesh_builds_the_layout_and_checkmesh_passes(name, tmp_path, foam_env):
    case = CASES[name]()
    mesh = case.mesh
    folder = _make_case(tmp_path / name, case)
    run_foam("blockMesh", folder, foam_env)
    report = run_foam("checkMesh", folder, foam_env)

    failed = [line for line in report.splitlines() if "***" in line or "Failed" in line]
    assert not failed, "\n".join(failed)
    assert "Mesh OK." in report
    cells = int(re.search(r"^\s*cells:\s+(\d+)", report, re.MULTILINE).group(1))
    assert cells == mesh.n_quads

    polymesh = folder / "constant" / "polyMesh"
    patches = foam_patches(polymesh / "boundary")
    assert set(patches) == {*mesh.patch_names, EMPTY_PATCH}  # no defaultFaces
    assert patches[EMPTY_PATCH] == ("empty", 2 * mesh.n_quads)
    # By convention (the writer got no types): holes are walls, the rest plain patches.
    kinds = layout_patch_types(case.layout)
    for k, patch in enumerate(mesh.patch_names):
        expected = "wall" if kinds[patch] == "wall" else "patch"
        assert patches[patch] == (expected, int((mesh.boundary_patches == k).sum()))

    # blockMesh spreads the nodes along the layout edges as the mesh does: same nodes there,
    # so the same boundary polygon and the same area.
    points = _points(polymesh / "points")
    assert len(points) == 2 * mesh.n_points
    bottom = points[np.isclose(points[:, 2], 0.0)][:, :2]
    assert len(bottom) == mesh.n_points
    boundary = mesh.points[np.unique(mesh.boundary_edges)]
    distance = np.min(np.linalg.norm(boundary[:, None, :] - bottom[None, :, :], axis=2), axis=1)
    assert distance.max() < 1e-9
    volume = float(re.search(r"Total volume = (\S+)", report).group(1).rstrip("."))
    assert volume / THICKNESS == pytest.approx(mesh_quality(mesh).signed_area.sum(), rel=1e-5)


def test_nodes_smoothed_off_an_edge_still_give_increasing_fractions(tmp_path):
    # glyph_B by ma: nodes the smoothing moved off a curved interior edge projected onto its
    # polyline in a tie, and the blockMeshDict was refused ("edge 33 needs 9 increasing
    # fractions from 0 to 1", exit 2 for an internal inconsistency).
    import quadblock
    from quadblock.writers.openfoam import fractions_from_mesh

    corpus = Path(__file__).parent / "corpus"
    (domain,) = quadblock.read(corpus / "glyph_B.json")
    result = quadblock.mesh(domain, method="ma")
    fractions = fractions_from_mesh(result.layout, result.mesh, result.intervals)
    assert all(np.all(np.diff(f) > 0) and f[0] == 0 and f[-1] == 1 for f in fractions)
    out = tmp_path / "system" / "blockMeshDict"
    quadblock.write(out, result)
    assert "edgeGrading" in out.read_text() or "simpleGrading" in out.read_text()
