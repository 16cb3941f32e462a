"""Histograms of element quality, drawn like the paper's Figs 24-26 (§8).

Three panels: scaled Jacobian, minimum angle, aspect ratio; each bar is the percentage of the
elements whose measure falls in its bin, and each panel's title gives the average, minimum and
maximum (the paper's panel (d)). Several reports (one per method, as in the paper) are drawn as
grouped bars.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping

import numpy as np

from quadblock.quality import QualityReport

#: Bin edges of each panel; the first and last bins are open-ended where the edge is infinite.
BINS: dict[str, tuple[float, ...]] = {
    "scaled_jacobian": (-math.inf, 0.0, 0.5, 0.7, 0.8, 0.85, 0.9, 0.95, math.inf),
    "min_angle": (0.0, 30.0, 45.0, 60.0, 70.0, 80.0, 85.0, math.inf),
    "aspect_ratio": (1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 3.0, math.inf),
}
TITLES = {
    "scaled_jacobian": "Scaled Jacobian",
    "min_angle": "Minimum angle (°)",
    "aspect_ratio": "Aspect ratio",
}


def bin_labels(edges) -> list[str]:
    """``"<0"``, ``"0.5-0.7"``, ``">=0.95"``: one label per bin."""
    labels = []
    for lo, hi in itertools.pairwise(edges):
        if math.isinf(lo):
            labels.append(f"<{hi:g}")
        elif math.isinf(hi):
            labels.append(f"≥{lo:g}")
        else:
            labels.append(f"{lo:g}-{hi:g}")
    return labels


def percentages(values, edges) -> np.ndarray:
    """Percent of ``values`` ((m,) float) in each bin ``[edges[k], edges[k + 1])``: ``(b,)``.

    Values below the first edge count in the first bin, so that every element is in a bar.
    """
    values = np.asarray(values, dtype=float)
    inner = np.asarray(edges[1:-1], dtype=float)
    index = np.searchsorted(inner, values, side="right")
    counts = np.bincount(index, minlength=len(edges) - 1)
    return 100.0 * counts / max(len(values), 1)


def _reports(report) -> dict[str, QualityReport]:
    if isinstance(report, QualityReport):
        return {"": report}
    if isinstance(report, Mapping):
        return dict(report)
    raise TypeError("expected a QualityReport or a mapping of label -> QualityReport")


def draw_histograms(axes, report) -> None:
    """Draw the three panels on three matplotlib axes.

    Parameters
    ----------
    axes : sequence of 3 matplotlib Axes
    report : QualityReport, or mapping of label -> QualityReport
    """
    reports = _reports(report)
    width = 0.8 / len(reports)
    for ax, (measure, edges) in zip(axes, BINS.items(), strict=True):
        labels = bin_labels(edges)
        x = np.arange(len(labels))
        lines = []
        for k, (label, rep) in enumerate(reports.items()):
            values = getattr(rep, measure)
            shift = (k - (len(reports) - 1) / 2) * width
            bars = ax.bar(x + shift, percentages(values, edges), width, label=label or None)
            if len(reports) == 1:
                ax.bar_label(bars, fmt="%.1f", fontsize=7, padding=1)
            if len(values):
                lines.append(
                    f"{label + ': ' if label else ''}avg {np.mean(values):.3g}, "
                    f"min {np.min(values):.3g}, max {np.max(values):.3g}"
                )
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
        ax.set_ylabel("elements (%)")
        ax.set_ylim(0, 105)
        ax.set_title(TITLES[measure] + ("\n" + "\n".join(lines) if lines else ""), fontsize=9)
        if len(reports) > 1:
            ax.legend(fontsize=7)


def histograms(report, path: str | os.PathLike) -> None:
    """Save the three quality histograms of ``report`` to an image file ``path``.

    Parameters
    ----------
    report : QualityReport, or mapping of label -> QualityReport
        Several reports (e.g. one per method) are drawn side by side in each bin.
    path : path of the image (its extension picks the format: .png, .pdf, .svg)
    """
    from matplotlib.figure import Figure

    from quadblock.plotting import save_figure

    fig = Figure(figsize=(13.0, 4.2))
    axes = fig.subplots(1, 3)
    draw_histograms(axes, report)
    fig.tight_layout()
    save_figure(fig, path)
