"""Draw the inward-offset pattern and its singularities, like the paper's Figs 13, 15 and 18."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title
from quadblock.plotting.domain import draw_domain

SINGULARITY_STYLE = {
    1: ("*", "#1f6fd1", 13, "+1 (valence 5)"),
    -1: ("v", "#d1321f", 9, "-1 (valence 3)"),
}


def draw_offset(ax, pattern, singularities: Sequence = (), radii: bool = True) -> None:
    """Draw an :class:`~quadblock.offset.OffsetPattern` and its singularities on ``ax``.

    The domain is filled, each offset step is a thin line coloured from the boundary (dark) to
    the last shape (light), global invalid loops are hatched, local ones dotted, and the
    singularities are marked (-1: red triangle, +1: blue star) with short arrows along their
    radii.
    """
    import matplotlib
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    domain = pattern.domain
    draw_domain(ax, domain, corners=False)
    dev = domain.tolerance.sample
    steps = pattern.steps[1:]
    colours = matplotlib.colormaps["viridis"]
    for j, step in enumerate(steps):
        colour = colours(0.1 + 0.75 * j / max(len(steps) - 1, 1))
        for loop in step.loops:
            ring = loop.sample(dev)
            ring = np.vstack([ring, ring[:1]])
            ax.plot(ring[:, 0], ring[:, 1], color=colour, lw=0.7, zorder=2)
        for inv in step.invalid:
            if not inv.is_global:
                ring = inv.rings[0]
                ax.plot(ring[:, 0], ring[:, 1], color="#888", lw=0.5, ls=":", zorder=2)
    labelled = False
    for gil in pattern.gils:
        vertices, codes = [], []
        for ring in gil.rings:
            vertices.extend(ring)
            codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 1))
        ax.add_patch(
            PathPatch(
                MplPath(vertices, codes),
                facecolor="none",
                edgecolor="#8e2c1f",
                hatch="////",
                lw=0.8,
                zorder=3,
                label=None if labelled else "global invalid loop",
            )
        )
        labelled = True
    seen = set()
    span = float(np.hypot(*(np.subtract(domain.bounds[2:], domain.bounds[:2]))))
    arrow = min(pattern.size, 0.06 * span)
    for s in singularities:
        marker, colour, size, label = SINGULARITY_STYLE[1 if s.index > 0 else -1]
        ax.plot(
            *s.point,
            marker,
            color=colour,
            ms=size,
            mec="k",
            mew=0.6,
            zorder=6,
            label=None if label in seen else label,
        )
        seen.add(label)
        if radii and s.radii:
            r = np.asarray(s.radii)
            ax.quiver(
                np.full(len(r), s.point[0]),
                np.full(len(r), s.point[1]),
                r[:, 0] * arrow,
                r[:, 1] * arrow,
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.003,
                color=colour,
                alpha=0.7,
                zorder=5,
            )
    ax.set_aspect("equal")
    ax.autoscale_view()


def plot_offset(pattern, singularities: Sequence, path, title: str = "", window=None) -> None:
    """Write a picture of the offset pattern, its GILs and its singularities to ``path``."""
    d = pattern.domain
    fig, ax = figure(9.0, bounds=picture_bounds(d.bounds, window))
    draw_offset(ax, pattern, singularities)
    total = sum(s.index for s in singularities)
    text = (
        f"inward offset: {len(pattern.steps) - 1} steps of {pattern.distance:.3g}, "
        f"{len(pattern.gils)} GIL(s), χ {pattern.chi[0]} → {max(pattern.chi)} · "
        f"N_R = {d.n_r}, Σ index = {total}"
    )
    set_title(ax, title, text)
    legend_outside(ax)
    frame(ax, window)
    save_figure(fig, path)
