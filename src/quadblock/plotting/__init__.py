"""Pictures of each stage's results; only the CLI and users import this (matplotlib).

Every picture is one region, sized to the region's (or the window's) proportions, with its
legend outside the domain and at most :data:`MAX_PIXELS` on its longer side.
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

#: The longest side of a saved picture, in pixels: the resolution drops past it.
MAX_PIXELS = 2400
#: The resolution of a picture under :data:`MAX_PIXELS`.
DPI = 150
#: The height of a picture over its width, at most and at least (a long channel or a tall
#: tower still gets a readable strip).
ASPECT_RANGE = (0.3, 1.2)


def save_figure(fig, path: str | os.PathLike) -> None:
    """Save ``fig`` through a temporary file, at most :data:`MAX_PIXELS` across, then close it."""
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from quadblock.writers import atomic_path

    box = fig.get_tightbbox(FigureCanvasAgg(fig).get_renderer())
    dpi = min(DPI, MAX_PIXELS / max(box.width, box.height, 1e-9))
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=Path(path).suffix[1:] or "png")
    plt.close(fig)


def figure(width: float = 8.0, height: float = 6.0, *, bounds=None):
    """A new figure and axes; with ``bounds`` (x0, y0, x1, y1) its height follows their shape."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if bounds is not None:
        x0, y0, x1, y1 = bounds
        aspect = (y1 - y0) / max(x1 - x0, 1e-300)
        height = width * min(max(aspect, ASPECT_RANGE[0]), ASPECT_RANGE[1])
    return plt.subplots(figsize=(width, height))


def frame(ax, window=None) -> None:
    """Equal axes around what is drawn, or around ``window`` (x0, y0, x1, y1) for a close-up."""
    ax.set_aspect("equal")
    ax.autoscale_view()
    if window is not None:
        x0, y0, x1, y1 = window
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        # Labels are not clipped by default: those outside the window would widen the picture.
        for text in ax.texts:
            text.set_clip_on(True)


def set_title(ax, title: str, text: str, width: int = 90) -> None:
    """``title`` over ``text``, wrapped so that a long line never widens the picture."""
    lines = [title] if title else []
    lines += textwrap.wrap(text, width)
    ax.set_title("\n".join(lines), fontsize=9)


def legend_outside(ax, handles=None) -> None:
    """The legend to the right of the axes, where it covers no part of the domain."""
    if handles is None:
        handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)


def picture_bounds(bounds, window=None):
    """The rectangle a picture shows: ``window`` when given, else ``bounds``."""
    return tuple(window) if window is not None else tuple(bounds)
