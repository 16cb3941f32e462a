"""Draw the inward-offset pattern and its singularities, like the paper's Figs 13, 15 and 18."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title
from quadblock.plotting.domain import draw_domain
from quadblock.plotting.layout import mark_point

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
    domain = pattern.domain
    draw_domain(ax, domain, corners=False)
    _draw_steps(ax, pattern)
    _draw_global_invalid_loops(ax, pattern)
    span = float(np.hypot(*(np.subtract(domain.bounds[2:], domain.bounds[:2]))))
    arrow = min(pattern.size, 0.06 * span) if radii else 0.0
    seen: set[str] = set()
    for s in singularities:
        _draw_singularity(ax, s, arrow=arrow, seen=seen)
    ax.set_aspect("equal")
    ax.autoscale_view()


def _draw_steps(ax, pattern) -> None:
    """Each offset step as thin lines coloured from the boundary (dark) to the last shape
    (light), its local invalid loops dotted."""
    import matplotlib

    dev = pattern.domain.tolerance.sample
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


def _draw_global_invalid_loops(ax, pattern) -> None:
    """The global invalid loops, hatched; the first one in the legend."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    for k, gil in enumerate(pattern.gils):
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
                label=None if k else "global invalid loop",
            )
        )


def _draw_singularity(ax, s, *, arrow: float, seen: set) -> None:
    """The marker of singularity ``s`` and arrows ``arrow`` long along its radii (none for 0)."""
    marker, colour, size, label = SINGULARITY_STYLE[1 if s.index > 0 else -1]
    mark_point(
        ax, s.point, marker, colour, size=size, edge_width=0.6, zorder=6, label=label, seen=seen
    )
    if arrow and s.radii:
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
