"""Pictures of a comparison (paper §8): the four meshes side by side, their quality histograms.

The paper shows the meshes of its four methods in Figs 20-22 and their quality in Figs 24-26;
:func:`plot_meshes` and :func:`plot_histograms` draw the same for a
:class:`~quadblock.compare.Comparison`.
"""

from __future__ import annotations

import os
import textwrap
from typing import Any

import numpy as np

from quadblock.plotting import save_figure
from quadblock.plotting.layout import SINGULARITY_STYLE
from quadblock.plotting.mesh import draw_mesh

#: Face colours of the elements of a peer's mesh.
QUAD_COLOUR = "#cfe3f5"
TRIANGLE_COLOUR = "#f5b971"


def draw_elements(ax, points, quads, triangles=None, quality=None) -> None:
    """Draw an unstructured mesh: quads, leftover triangles, irregular interior nodes.

    Parameters
    ----------
    ax : matplotlib Axes
    points : (n, 2) float
    quads : (m, 4) int
    triangles : (t, 3) int, optional
    quality : QualityReport, optional
        Its valences mark the interior nodes of valence other than 4.
    """
    from matplotlib.collections import PolyCollection

    points = np.asarray(points, dtype=float)
    style: dict[str, Any] = {"edgecolors": "#333", "linewidths": 0.3}
    ax.add_collection(PolyCollection(points[np.asarray(quads)], facecolors=QUAD_COLOUR, **style))
    if triangles is not None and len(triangles):
        tris = PolyCollection(points[np.asarray(triangles)], facecolors=TRIANGLE_COLOUR, **style)
        ax.add_collection(tris)
        ax.plot([], [], "s", color=TRIANGLE_COLOUR, label=f"{len(triangles)} triangles")
    if quality is not None:
        _mark_irregular(ax, points, quality)
    ax.set_aspect("equal")
    ax.autoscale_view()


def _mark_irregular(ax, points, quality) -> None:
    irregular = np.flatnonzero(quality.interior & (quality.valence != 4))
    for valence in np.unique(quality.valence[irregular]):
        nodes = irregular[quality.valence[irregular] == valence]
        marker, colour, _ = SINGULARITY_STYLE.get(int(np.sign(valence - 4)), ("o", "k", ""))
        if abs(int(valence) - 4) > 1:
            marker, colour = "o", "k"
        ax.plot(
            points[nodes, 0],
            points[nodes, 1],
            marker,
            color=colour,
            ms=7,
            mec="k",
            mew=0.5,
            ls="none",
            label=f"valence {int(valence)} ({len(nodes)})",
            zorder=5,
        )


def _panel_title(result, reference) -> str:
    if not result.ok:
        return result.label
    s = result.quality.summary()
    count = f"{result.elements} elements"
    if reference and result.method != "ma":
        count += f" ({100.0 * (result.elements - reference) / reference:+.1f}%)"
    return (
        f"{result.label}\n{count}, SJ min {s['scaled_jacobian_min']:.3f} avg "
        f"{s['scaled_jacobian_avg']:.3f}, {result.seconds:.3g} s"
    )


def plot_meshes(comparison, path: str | os.PathLike, title: str = "") -> None:
    """Draw the meshes of a comparison, two by two, to the image file ``path``.

    A row without a mesh is an empty panel that says why.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xmin, ymin, xmax, ymax = comparison.domain.bounds
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-300)
    width = 6.0
    height = min(max(width * aspect, 2.5), 8.0) + 0.9
    results = comparison.results
    rows = (len(results) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(2 * width, rows * height), squeeze=False)
    reference = comparison.reference
    for ax, result in zip(axes.ravel(), results, strict=False):
        if result.ok and result.meshed is not None:
            draw_mesh(ax, result.meshed.mesh, result.quality)
        elif result.ok:
            draw_elements(ax, result.points, result.quads, result.triangles, result.quality)
        else:
            ax.text(
                0.5,
                0.5,
                textwrap.fill(result.status, 50),
                ha="center",
                va="center",
                transform=ax.transAxes,
                fontsize=9,
            )
            ax.set_axis_off()
        ax.set_title(_panel_title(result, reference), fontsize=9)
        handles, _ = ax.get_legend_handles_labels()
        if handles:
            ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    for ax in axes.ravel()[len(results) :]:
        ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)


def plot_histograms(comparison, path: str | os.PathLike) -> None:
    """Draw the quality histograms of every row that has a mesh, grouped by bin (Figs 24-26)."""
    from quadblock.plotting.quality import histograms

    reports = {r.label: r.quality for r in comparison.results if r.ok}
    if reports:
        histograms(reports, path)
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 2))
    ax.text(0.5, 0.5, "no method made a mesh", ha="center", va="center")
    ax.set_axis_off()
    save_figure(fig, path)
