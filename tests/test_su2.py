"""SU2 mesh files: written by quadblock, read back by a parser of SU2's rules and by meshio.

The parser below follows SU2's mesh-file documentation (and ``CSU2ASCIIMeshReaderFVM``):
``NDIME=``, ``NELEM=`` lines of a VTK type and its nodes, ``NPOIN=`` lines of coordinates,
``NMARK=`` markers each with ``MARKER_TAG=`` and ``MARKER_ELEMS=``. It knows nothing of the
writer; it refuses anything else.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadblock.writers.registry import format_of, write_mesh
from quadblock.writers.su2 import marker_tags
from writer_meshes import rectangle_2x1_case, writer_case  # noqa: F401 (the fixture `case`)

NODES_OF_TYPE = {3: 2, 5: 3, 9: 4}  # SU2's element types: VTK line, triangle, quad


def _keyword(lines, name: str) -> str:
    line = next(lines)
    key, sep, value = line.partition("=")
    assert sep and key.strip() == name, f"expected {name}=, got {line!r}"
    return value.strip()


def parse_su2(text: str):
    """``(ndime, elements (type, nodes), points (n, d), {tag: [(type, nodes)]})``."""
    lines = iter(
        line.split("%")[0].strip() for line in text.splitlines() if line.split("%")[0].strip()
    )
    ndime = int(_keyword(lines, "NDIME"))
    elements = []
    for k in range(int(_keyword(lines, "NELEM"))):
        values = [int(v) for v in next(lines).split()]
        kind, count = values[0], NODES_OF_TYPE[values[0]]
        assert len(values) in (1 + count, 2 + count)
        if len(values) == 2 + count:
            assert values[-1] == k  # the optional element index
        elements.append((kind, values[1 : 1 + count]))
    points = []
    for k in range(int(_keyword(lines, "NPOIN"))):
        values = next(lines).split()
        assert len(values) in (ndime, ndime + 1)
        if len(values) == ndime + 1:
            assert int(values[-1]) == k
        points.append([float(v) for v in values[:ndime]])
    markers = {}
    for _ in range(int(_keyword(lines, "NMARK"))):
        tag = _keyword(lines, "MARKER_TAG")
        assert tag and " " not in tag and tag not in markers
        edges = []
        for _ in range(int(_keyword(lines, "MARKER_ELEMS"))):
            values = [int(v) for v in next(lines).split()]
            assert len(values) == 1 + NODES_OF_TYPE[values[0]]
            edges.append((values[0], values[1:]))
        markers[tag] = edges
    assert next(lines, None) is None, "text after the last marker"
    return ndime, elements, np.array(points), markers


def test_su2_file_follows_the_format_and_holds_the_mesh(case, tmp_path):
    mesh = case.mesh
    path = tmp_path / "mesh.su2"
    write_mesh(path, mesh)
    ndime, elements, points, markers = parse_su2(path.read_text())
    assert ndime == 2
    assert {kind for kind, _ in elements} == {9}
    np.testing.assert_array_equal(np.array([nodes for _, nodes in elements]), mesh.quads)
    np.testing.assert_array_equal(points, mesh.points)  # 17 digits: exact
    assert list(markers) == list(mesh.patch_names)
    for k, name in enumerate(mesh.patch_names):
        assert {kind for kind, _ in markers[name]} == {3}
        edges = np.array([nodes for _, nodes in markers[name]])
        np.testing.assert_array_equal(edges, mesh.boundary_edges[mesh.boundary_patches == k])


def test_su2_quads_are_counter_clockwise_and_markers_cover_the_boundary(case, tmp_path):
    path = tmp_path / "mesh.su2"
    write_mesh(path, case.mesh)
    _, elements, points, markers = parse_su2(path.read_text())
    quads = np.array([nodes for _, nodes in elements])
    x, y = points[quads][..., 0], points[quads][..., 1]
    area = 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)
    assert (area > 0).all()
    # Edges of one quad only are the boundary; each is in exactly one marker.
    count: dict[frozenset, int] = {}
    for q in quads:
        for a, b in zip(q, np.roll(q, -1), strict=True):
            count[frozenset((a, b))] = count.get(frozenset((a, b)), 0) + 1
    boundary = {e for e, c in count.items() if c == 1}
    marked = [frozenset(nodes) for edges in markers.values() for _, nodes in edges]
    assert len(marked) == len(set(marked)) and set(marked) == boundary


def test_su2_read_back_by_meshio(case, tmp_path):
    meshio = pytest.importorskip("meshio")
    mesh = case.mesh
    path = tmp_path / "mesh.su2"
    write_mesh(path, mesh)
    back = meshio.read(path)
    np.testing.assert_array_equal(back.points[:, :2], mesh.points)
    blocks = {
        block.type: (block.data, tags)
        for block, tags in zip(back.cells, back.cell_data["su2:tag"], strict=True)
    }
    np.testing.assert_array_equal(blocks["quad"][0], mesh.quads)
    lines, tags = blocks["line"]
    # meshio numbers the markers 1, 2, ... in the order of the file.
    for k in range(len(mesh.patch_names)):
        np.testing.assert_array_equal(
            lines[tags == k + 1], mesh.boundary_edges[mesh.boundary_patches == k]
        )


def test_patch_names_become_one_word_marker_tags_and_empty_patches_none(tmp_path):
    mesh = rectangle_2x1_case().mesh
    names = ("far field", "far_field", "wall=1", "inlet", "unused")
    renamed = dataclasses.replace(mesh, patch_names=names)
    path = tmp_path / "mesh.su2"
    write_mesh(path, renamed)
    _, _, _, markers = parse_su2(path.read_text())
    used = [names[k] for k in np.unique(mesh.boundary_patches)]
    assert list(markers) == marker_tags(used)
    assert "unused" not in markers


def test_su2_is_chosen_by_its_extension():
    assert format_of("wing.SU2") == "su2"
