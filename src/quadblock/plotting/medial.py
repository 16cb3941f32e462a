"""Draw the medial-axis method: axis, tracks by type, medial radii by n, singularities.

Colours follow the paper: tracks of type 1, 2, 3, 4 in green, blue, purple and yellow
(Fig. 6b); the pair of medial radii at a sample coloured by the elements of its medial angle
(Fig. 8: green one element, blue two; orange none); -1 singularities as red down-triangles,
+1 as blue pentagons.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadblock.plotting import figure, frame, legend_outside, picture_bounds, save_figure, set_title
from quadblock.plotting.domain import draw_domain

TRACK_COLOURS = {1: "#2ecc71", 2: "#3498db", 3: "#9b59b6", 4: "#f1c40f"}
ANGLE_COLOURS = {0: "#e67e22", 1: "#27ae60", 2: "#2c6fbb"}
NEGATIVE_STYLE: dict[str, Any] = {
    "marker": "v",
    "color": "#d62728",
    "ms": 10,
    "mec": "k",
    "mew": 0.6,
}
POSITIVE_STYLE: dict[str, Any] = {
    "marker": "p",
    "color": "#1f4fd1",
    "ms": 11,
    "mec": "k",
    "mew": 0.6,
}


def _boundary_between(boundary, loop: int, s_a: float, s_b: float) -> np.ndarray:
    """(k, 2) float: polyline vertices strictly between arc lengths s_a and s_b (forward)."""
    lo, hi = boundary.loop_offsets[loop], boundary.loop_offsets[loop + 1]
    s = boundary.s[lo:hi]
    length = float(boundary.loop_length[loop])
    span = (s_b - s_a) % length
    rel = (s - s_a) % length
    inside = np.flatnonzero((rel > 0) & (rel < span))
    inside = inside[np.argsort(rel[inside])]
    return boundary.points[lo + inside]


def track_polygons(tracks) -> list[np.ndarray]:
    """The region of every track as a closed polyline ((k, 2) float), counter-clockwise."""
    samples = tracks.samples
    boundary = tracks.axis.boundary
    polygons = []
    for t in range(len(tracks)):
        lo, hi = tracks.slot_offsets[t], tracks.slot_offsets[t + 1]
        slots = list(zip(tracks.slot_sample[lo:hi], tracks.slot_tau[lo:hi], strict=True))
        if not slots:
            polygons.append(boundary.points[boundary.loop_offsets[0] : boundary.loop_offsets[1]])
            continue
        pts = []
        for i, (sample, tau) in enumerate(slots):
            nxt, nxt_tau = slots[(i + 1) % len(slots)]
            a_side = 1 if tau > 0 else 0
            b_side = 0 if nxt_tau > 0 else 1
            pts.append(samples.points[sample])
            pts.append(samples.feet[sample, a_side])
            loop = int(samples.foot_loop[sample, a_side])
            pts.extend(
                _boundary_between(
                    boundary, loop, samples.foot_s[sample, a_side], samples.foot_s[nxt, b_side]
                )
            )
            pts.append(samples.feet[nxt, b_side])
        polygons.append(np.asarray(pts))
    return polygons


def draw_medial(ax, result, radii: bool = True, tracks: bool = True) -> None:
    """Draw a :class:`~quadblock.medial.singularities.MedialSingularities` on ``ax``."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    tr = result.tracks
    axis = tr.axis
    domain = axis.domain
    draw_domain(ax, domain, corners=False, fill=not tracks)
    handles: list[Any] = []  # legend artists: patches and lines
    if tracks and len(tr):
        polys = track_polygons(tr)
        colours = [TRACK_COLOURS[int(t)] for t in tr.type]
        ax.add_collection(
            PolyCollection(
                polys, facecolors=colours, edgecolors="white", linewidths=0.3, alpha=0.45, zorder=1
            )
        )
        counts = tr.counts()
        handles += [
            Patch(color=TRACK_COLOURS[t], alpha=0.6, label=f"type {t} track ({counts[t]})")
            for t in (1, 2, 3, 4)
            if counts[t]
        ]
    if radii and len(tr.samples):
        s = tr.samples
        segs: list[np.ndarray] = []
        cols: list[str] = []
        for side in (0, 1):
            # An altered radius (Fig. 9) is drawn up to the cross arm through its corner.
            reach = np.einsum("ij,ij->i", s.feet[:, side] - s.points, s.radii[:, side])
            ends = s.points + np.maximum(reach, 0.0)[:, None] * s.radii[:, side]
            segs.extend(np.stack([s.points, ends], axis=1))
            cols.extend(ANGLE_COLOURS.get(int(n), "k") for n in s.n)
        ax.add_collection(LineCollection(segs, colors=cols, linewidths=0.6, zorder=2))
        for n in sorted(set(s.n.tolist())):
            handles.append(
                Line2D(
                    [], [], color=ANGLE_COLOURS.get(n, "k"), lw=1.2, label=f"medial angle, n = {n}"
                )
            )
    lines = [axis.polyline(e) for e in range(axis.edge_count)]
    if lines:
        ax.add_collection(LineCollection(lines, colors="k", linewidths=1.3, zorder=3))
    ax.plot(*axis.vertex_points.T, "o", color="k", ms=3, zorder=4)
    handles.append(Line2D([], [], color="k", lw=1.3, label="medial axis"))
    neg = np.array([s.point for s in result.singularities if s.index < 0]).reshape(-1, 2)
    pos = np.array([s.point for s in result.singularities if s.index > 0]).reshape(-1, 2)
    if neg.size:
        ax.plot(*neg.T, ls="none", zorder=6, **NEGATIVE_STYLE)
        handles.append(
            Line2D([], [], ls="none", label=f"-1 (valence 3) x{len(neg)}", **NEGATIVE_STYLE)
        )
    if pos.size:
        ax.plot(*pos.T, ls="none", zorder=6, **POSITIVE_STYLE)
        handles.append(
            Line2D([], [], ls="none", label=f"+1 (valence 5) x{len(pos)}", **POSITIVE_STYLE)
        )
    legend_outside(ax, handles)
    ax.set_aspect("equal")
    ax.autoscale_view()


def plot_medial(found, path, title: str = "", window=None) -> None:
    """Write a picture of one :class:`SingularitySet` of the ``"ma"`` method."""
    fig, ax = figure(9.0, bounds=picture_bounds(found.domain.bounds, window))
    draw_medial(ax, found.details)
    text = (
        f"N_R = {found.n_r}: {found.positive} x (+1), {found.negative} x (-1), h = {found.size:.3g}"
    )
    set_title(ax, title, text)
    frame(ax, window)
    save_figure(fig, path)
