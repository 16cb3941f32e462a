"""Draw a quad mesh: elements coloured by quality or by block, irregular nodes marked.

Like the paper's Figs 19-22. :func:`plot_mesh` colours each element by its scaled Jacobian,
:func:`plot_mesh_blocks` by its block, with the block borders (the blocks alone, without the
mesh, are :func:`quadblock.plotting.layout.plot_layout`).
"""

from __future__ import annotations

import numpy as np

from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title
from quadblock.plotting.layout import SINGULARITY_STYLE, mark_point
from quadblock.regions import bounds_of, method_of

#: The colour map of the scaled Jacobian, and the range it spans (a quad under 0.5 is poor).
QUALITY_COLOURS = ("RdYlGn", 0.5, 1.0)


def draw_mesh(ax, mesh, quality=None, colour: str = "block"):
    """Draw ``mesh`` (a QuadMesh) on ``ax``: elements, block borders, singular nodes.

    Parameters
    ----------
    ax : matplotlib Axes
    mesh : QuadMesh
    quality : QualityReport, optional
        Marks the interior nodes of valence other than 4; needed for ``colour="quality"``.
    colour : {"block", "quality"}
        Fill each element by its block, or by its scaled Jacobian.

    Returns
    -------
    matplotlib PolyCollection
        The elements (a colour bar can be drawn from it).
    """
    import matplotlib
    from matplotlib.collections import LineCollection, PolyCollection

    polys = mesh.points[mesh.quads]
    if colour == "quality":
        name, low, high = QUALITY_COLOURS
        cells = PolyCollection(polys, cmap=name, edgecolors="#333", linewidths=0.3)
        cells.set_array(np.asarray(quality.scaled_jacobian))
        cells.set_clim(low, high)
    else:
        colours = matplotlib.colormaps["Pastel1"]
        faces = [colours(int(b) % colours.N) for b in mesh.block_ids]
        cells = PolyCollection(polys, facecolors=faces, edgecolors="#333", linewidths=0.3)
    ax.add_collection(cells)
    # Block borders from the mesh itself: smoothing moves them off the layout's lines.
    outlines = []
    for grid in mesh.block_nodes:
        ring = np.concatenate([grid[0, :], grid[1:, -1], grid[-1, -2::-1], grid[-2::-1, 0]])
        outlines.append(mesh.points[ring])
    ax.add_collection(LineCollection(outlines, colors="k", linewidths=1.0))
    if quality is not None:
        _mark_singular_nodes(ax, mesh, quality)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return cells


def _mark_singular_nodes(ax, mesh, quality) -> None:
    irregular = quality.interior & (quality.valence != 4)
    seen: set[str] = set()
    for node in np.flatnonzero(irregular):
        index = int(np.sign(quality.valence[node] - 4))
        marker, colour, label = SINGULARITY_STYLE.get(index, ("o", "k", "?"))
        label = f"valence {quality.valence[node]}"
        mark_point(
            ax,
            mesh.points[node],
            marker,
            colour,
            size=9,
            edge_width=0.5,
            zorder=5,
            label=label,
            seen=seen,
        )


def _summary(result) -> str:
    s = result.quality.summary()
    return (
        f"{result.mesh.n_quads} quads, {result.mesh.n_blocks} blocks ({method_of(result)});"
        f" scaled Jacobian min {s['scaled_jacobian_min']:.3f} avg {s['scaled_jacobian_avg']:.3f}"
    )


def plot_mesh(result, path, title: str = "", window=None) -> None:
    """Write a picture of a ``MeshedDomain`` or ``MeshedRegions``, by scaled Jacobian."""
    fig, ax = figure(9.0, bounds=picture_bounds(bounds_of(result), window))
    cells = draw_mesh(ax, result.mesh, result.quality, colour="quality")
    fig.colorbar(
        cells, ax=ax, label="scaled Jacobian", location="bottom", shrink=0.6, fraction=0.04, pad=0.1
    )
    set_title(ax, title, _summary(result))
    legend_outside(ax)
    frame(ax, window)
    save_figure(fig, path)


def plot_mesh_blocks(result, path, title: str = "", window=None) -> None:
    """Write a picture of a ``MeshedDomain`` or ``MeshedRegions``, coloured by block."""
    fig, ax = figure(9.0, bounds=picture_bounds(bounds_of(result), window))
    draw_mesh(ax, result.mesh, result.quality, colour="block")
    set_title(ax, title, _summary(result))
    legend_outside(ax)
    frame(ax, window)
    save_figure(fig, path)
