"""Draw a domain: its curves coloured by kind and its corners labelled by n (eq. 3)."""

from __future__ import annotations

from quadblock.geometry.domain import Domain
from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title

CURVE_COLOURS = {
    "line": "#1f3b73",
    "arc": "#c0392b",
    "elliptical_arc": "#8e44ad",
    "bezier": "#16a085",
    "bspline": "#d35400",
}


def draw_domain(ax, domain: Domain, corners: bool = True, fill: bool = True) -> None:
    """Draw ``domain`` on the matplotlib axes ``ax``."""
    tol = domain.tolerance.sample
    if fill:
        from matplotlib.patches import PathPatch
        from matplotlib.path import Path as MplPath

        vertices, codes = [], []
        for loop in domain.loops:
            ring = loop.sample(tol)
            vertices.extend([*ring, ring[0]])
            codes.extend(
                [MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 1) + [MplPath.CLOSEPOLY]
            )
        ax.add_patch(PathPatch(MplPath(vertices, codes), facecolor="#eef2f7", edgecolor="none"))
    seen = set()
    for loop in domain.loops:
        for curve in loop.curves:
            pts = curve.sample(tol)
            label = curve.kind if curve.kind not in seen else None
            seen.add(curve.kind)
            ax.plot(
                pts[:, 0], pts[:, 1], color=CURVE_COLOURS.get(curve.kind, "k"), lw=1.6, label=label
            )
    if corners:
        for c in domain.corners:
            ax.plot(*c.point, "o", ms=5, color="#e67e22" if c.is_concave else "#2c3e50")
            ax.annotate(
                f"n={c.n}\n{c.angle_deg:.0f}°",
                c.point,
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=7,
            )
    ax.set_aspect("equal")


def plot_domain(domain: Domain, path, title: str = "", window=None) -> None:
    """Write a picture of ``domain`` with each corner labelled by its n.

    ``window`` (x0, y0, x1, y1) shows only that rectangle, for a close-up.
    """
    fig, ax = figure(9.0, bounds=picture_bounds(domain.bounds, window))
    draw_domain(ax, domain)
    set_title(ax, title, f"χ = {domain.chi}, N_R = {domain.n_r}")
    legend_outside(ax)
    frame(ax, window)
    save_figure(fig, path)
