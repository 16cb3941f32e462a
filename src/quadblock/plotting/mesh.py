"""Draw a quad mesh: elements coloured by block, irregular nodes marked (paper Figs 19-22)."""

from __future__ import annotations

import numpy as np

from quadblock.plotting import figure, save_figure
from quadblock.plotting.layout import SINGULARITY_STYLE


def draw_mesh(ax, mesh, quality=None) -> None:
    """Draw ``mesh`` (a QuadMesh) on ``ax``: elements by block, block borders, singular nodes."""
    import matplotlib
    from matplotlib.collections import LineCollection, PolyCollection

    colours = matplotlib.colormaps["Pastel1"]
    polys = mesh.points[mesh.quads]
    faces = [colours(int(b) % colours.N) for b in mesh.block_ids]
    ax.add_collection(PolyCollection(polys, facecolors=faces, edgecolors="#333", linewidths=0.3))
    # Block borders from the mesh itself: smoothing moves them off the layout's lines.
    outlines = []
    for grid in mesh.block_nodes:
        ring = np.concatenate([grid[0, :], grid[1:, -1], grid[-1, -2::-1], grid[-2::-1, 0]])
        outlines.append(mesh.points[ring])
    ax.add_collection(LineCollection(outlines, colors="k", linewidths=1.0))
    if quality is not None:
        irregular = quality.interior & (quality.valence != 4)
        seen = set()
        for node in np.flatnonzero(irregular):
            index = int(np.sign(quality.valence[node] - 4))
            marker, colour, label = SINGULARITY_STYLE.get(index, ("o", "k", "?"))
            label = f"valence {quality.valence[node]}"
            ax.plot(
                *mesh.points[node],
                marker,
                color=colour,
                ms=9,
                mec="k",
                mew=0.5,
                label=None if label in seen else label,
                zorder=5,
            )
            seen.add(label)
    ax.set_aspect("equal")
    ax.autoscale_view()


def plot_mesh(result, path, title: str = "") -> None:
    """Write a picture of a :class:`~quadblock.pipeline.MeshedDomain`."""
    fig, ax = figure(9, 6)
    draw_mesh(ax, result.mesh, result.quality)
    s = result.quality.summary()
    text = (
        f"{result.mesh.n_quads} quads, {len(result.layout.blocks)} blocks ({result.layout.method});"
        f" scaled Jacobian min {s['scaled_jacobian_min']:.3f} avg {s['scaled_jacobian_avg']:.3f}"
    )
    ax.set_title(f"{title}\n{text}" if title else text, fontsize=9)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    save_figure(fig, path)
