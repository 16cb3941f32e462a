"""The report and the pictures of ``quadblock mesh``: which file gets what, by name."""

from __future__ import annotations

import json
from pathlib import Path

from quadblock.errors import OptionError

#: The picture options of ``quadblock mesh`` (their ``args`` attributes), in drawing order.
PICTURES = ("plot", "plot_blocks", "histograms")


def report_format(path) -> str:
    """``"json"`` or ``"html"``, by the report's extension; anything else is an option error."""
    suffix = Path(path).suffix.lower()
    if suffix in (".json", ".html", ".htm"):
        return "json" if suffix == ".json" else "html"
    raise OptionError(f"--report {path}: the name must end in .json or .html")


def write_report(path, result, *, title: str = "", extra: dict | None = None) -> None:
    """The run's report as JSON (with ``extra`` keys) or as an HTML page, by ``path``'s name."""
    if report_format(path) == "html":
        from quadblock.report_html import write_html_report

        write_html_report(path, result, title=title)
        return
    from quadblock.writers import atomic_path

    data = {**result.report(), **(extra or {})}
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def draw_picture(kind: str, path, result, *, title: str = "", window=None) -> None:
    """Draw picture ``kind`` (one of :data:`PICTURES`) of a meshed domain to ``path``.

    ``plot``: the mesh by scaled Jacobian; ``plot_blocks``: the mesh by block, with the block
    borders; ``histograms``: the quality histograms. ``window`` (x0, y0, x1, y1) is a close-up.
    """
    if kind == "plot":
        from quadblock.plotting.mesh import plot_mesh

        plot_mesh(result, path, title=title, window=window)
    elif kind == "plot_blocks":
        from quadblock.plotting.mesh import plot_mesh_blocks

        plot_mesh_blocks(result, path, title=title, window=window)
    elif kind == "histograms":
        from quadblock.plotting.quality import histograms

        histograms(result.quality, path)
    else:
        raise ValueError(f"kind must be one of {', '.join(PICTURES)}, not {kind!r}")
