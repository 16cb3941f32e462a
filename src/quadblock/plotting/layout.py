"""Draw a block layout: blocks, partition lines, singularities (like the paper's Fig. 12)."""

from __future__ import annotations

import numpy as np

from quadblock.layout.model import BlockLayout
from quadblock.layout.validate import block_polygon
from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title
from quadblock.plotting.domain import draw_domain

SINGULARITY_STYLE = {1: ("*", "#1f6fd1", "+1 (valence 5)"), -1: ("v", "#d1321f", "-1 (valence 3)")}


def mark_point(
    ax, point, marker: str, colour, *, size: float, edge_width: float, zorder: int, label, seen: set
) -> None:
    """One ``marker`` at ``point`` edged in black, in the legend as ``label`` the first time
    ``seen`` meets it (``seen`` takes it then)."""
    ax.plot(
        *point,
        marker,
        color=colour,
        ms=size,
        mec="k",
        mew=edge_width,
        label=None if label in seen else label,
        zorder=zorder,
    )
    seen.add(label)


def draw_layout(ax, layout: BlockLayout, label_blocks: bool = True) -> None:
    """Draw ``layout`` on the matplotlib axes ``ax``."""
    import matplotlib

    draw_domain(ax, layout.domain, corners=False, fill=False)
    colours = matplotlib.colormaps["Pastel1"]
    for b in range(len(layout.blocks)):
        outline = block_polygon(layout, b)
        ax.fill(outline[:, 0], outline[:, 1], color=colours(b % colours.N), alpha=0.8, lw=0)
        if label_blocks:
            c = outline.mean(axis=0)
            ax.text(c[0], c[1], str(b), fontsize=7, ha="center", va="center", color="#555")
    for edge in layout.edges:
        if not edge.on_boundary:
            ax.plot(edge.points[:, 0], edge.points[:, 1], color="#222", lw=1.2)
    seen: set[str] = set()
    for v in layout.vertices:
        if v.kind == "singularity":
            marker, colour, label = SINGULARITY_STYLE.get(np.sign(v.index), ("o", "k", "?"))
            mark_point(
                ax,
                v.point,
                marker,
                colour,
                size=11,
                edge_width=0.6,
                zorder=5,
                label=label,
                seen=seen,
            )
        elif v.kind in ("junction", "boundary"):
            ax.plot(*v.point, "o", color="#444", ms=2.5, zorder=4)
    ax.set_aspect("equal")


def plot_layout(layout: BlockLayout, path, title: str = "", window=None) -> None:
    """Write a picture of the blocks and their partition lines (``window``: a close-up)."""
    fig, ax = figure(9.0, bounds=picture_bounds(layout.domain.bounds, window))
    draw_layout(ax, layout)
    d = layout.domain
    text = f"{len(layout.blocks)} blocks, χ = {d.chi}, N_R = {d.n_r} ({layout.method})"
    set_title(ax, title, text)
    legend_outside(ax)
    frame(ax, window)
    save_figure(fig, path)
