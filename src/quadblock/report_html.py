"""The run's report as one self-contained HTML page (``quadblock mesh --report report.html``).

The page holds the mesh and the blocks as SVG that the wheel zooms and a drag pans (a few lines
of plain JavaScript, nothing fetched), the singular nodes marked (+1: valence 5, -1: valence
3), each cell's quality shown when the pointer is over it, the quality histograms and the
report's figures (counts, quality, stage times, notes).
"""

from __future__ import annotations

import html
import io
import json
import math
import os

import numpy as np

from quadblock.regions import bounds_of, method_of, regions_of

#: Past this many cells the page leaves out the cell-by-cell mesh (a browser slows down on
#: hundreds of thousands of SVG elements); the blocks and the figures are still drawn.
MAX_CELLS = 200_000

#: Pan and zoom of every ``svg.zoom`` (wheel: zoom about the pointer, drag: pan, double
#: click: back to all), and the quality of the cell under the pointer in ``#info``.
SCRIPT = """
for (const svg of document.querySelectorAll("svg.zoom")) {
  const vb = svg.viewBox.baseVal, home = [vb.x, vb.y, vb.width, vb.height];
  const at = (e, m) => { const p = svg.createSVGPoint(); p.x = e.clientX; p.y = e.clientY;
                         return p.matrixTransform(m || svg.getScreenCTM().inverse()); };
  svg.addEventListener("wheel", e => {
    e.preventDefault();
    const p = at(e), k = Math.exp(e.deltaY * 0.0015);
    vb.x = p.x - (p.x - vb.x) * k; vb.y = p.y - (p.y - vb.y) * k;
    vb.width *= k; vb.height *= k;
  }, {passive: false});
  let drag = null;
  svg.addEventListener("pointerdown", e => {
    const m = svg.getScreenCTM().inverse();
    drag = {m: m, p: at(e, m), x: vb.x, y: vb.y}; svg.setPointerCapture(e.pointerId);
  });
  svg.addEventListener("pointermove", e => {
    if (!drag) return;
    const p = at(e, drag.m); vb.x = drag.x - (p.x - drag.p.x); vb.y = drag.y - (p.y - drag.p.y);
  });
  svg.addEventListener("pointerup", () => { drag = null; });
  svg.addEventListener("dblclick", () => { [vb.x, vb.y, vb.width, vb.height] = home; });
}
const info = document.getElementById("info");
document.addEventListener("mouseover", e => {
  const q = e.target.dataset && e.target.dataset.q;
  if (!q) return;
  const [cell, block, sj, angle, ar] = q.split(" ");
  info.textContent = `cell ${cell} (block ${block}): scaled Jacobian ${sj}, ` +
                     `minimum angle ${angle}°, aspect ratio ${ar}`;
});
"""

STYLE = """
body { font: 14px system-ui, sans-serif; margin: 1.5em; color: #222; }
svg.zoom { width: 100%; height: 70vh; border: 1px solid #ccc; background: #fafafa;
           cursor: grab; touch-action: none; }
svg.zoom polygon, svg.zoom circle { vector-effect: non-scaling-stroke; }
svg.zoom polygon:hover { stroke: #000; stroke-width: 2; }
#info { position: sticky; top: 0; background: #fff; padding: 0.3em 0; min-height: 1.4em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
td, th { border: 1px solid #ddd; padding: 0.2em 0.6em; text-align: left; }
.histograms svg { max-width: 100%; height: auto; }
td.n { text-align: right; font-variant-numeric: tabular-nums; }
"""

#: Fill of the singular nodes' marks, by index (the pictures' colours).
SINGULAR_COLOURS = {1: "#1f6fd1", -1: "#d1321f"}


def html_report(result, title: str = "") -> str:
    """The page of a ``MeshedDomain`` or ``MeshedRegions``, as one string of HTML."""
    mesh, quality = result.mesh, result.quality
    report = result.report()
    domains = ", ".join(r.domain.name for r in regions_of(result) if r.domain.name)
    name = html.escape(title or domains or "quadblock mesh")
    if mesh.n_quads <= MAX_CELLS:
        mesh_view = _svg("mesh", result, _cells(mesh, quality))
    else:
        mesh_view = (
            f"<p>The mesh has {mesh.n_quads} cells, more than the {MAX_CELLS} this page draws "
            "one by one; the blocks are below.</p>"
        )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{name}: quadblock report</title><style>{STYLE}</style></head><body>",
        f"<h1>{name}</h1>",
        f"<p>{mesh.n_quads} quads, {mesh.n_points} nodes, {mesh.n_blocks} blocks "
        f"(method {html.escape(method_of(result))}). Wheel: zoom, drag: pan, double click: "
        "all of it; the pointer over a cell shows its quality.</p>",
        '<div id="info"></div>',
        "<h2>Mesh, by scaled Jacobian</h2>",
        mesh_view,
        "<h2>Blocks</h2>",
        _svg("blocks", result, _blocks(mesh)),
        "<h2>Quality</h2>",
        _histograms(quality),
        "<h2>Figures</h2>",
        _figures_table(report),
        f'<script type="application/json" id="report">{_json(report)}</script>',
        f"<script>{SCRIPT}</script>",
        "</body></html>",
    ]
    return "\n".join(parts)


def write_html_report(path: str | os.PathLike, result, title: str = "") -> None:
    """Write :func:`html_report` to ``path``, whole or not at all."""
    from pathlib import Path

    from quadblock.writers import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(html_report(result, title), encoding="utf-8")


def _digits(span: float) -> int:
    """Decimals that resolve a hundred-thousandth of ``span``."""
    return max(0, math.ceil(-math.log10(max(span, 1e-300) * 1e-5)))


def _coordinates(points: np.ndarray, digits: int) -> list[str]:
    """``"x,y"`` of every point, rounded to ``digits`` decimals."""
    return [f"{x:.{digits}f},{y:.{digits}f}" for x, y in np.round(points, digits)]


def _svg(ident: str, result, body: str) -> str:
    """An ``svg.zoom`` of the domain's bounds (y up), around ``body`` and the singular nodes."""
    x0, y0, x1, y1 = bounds_of(result)
    pad = 0.03 * max(x1 - x0, y1 - y0)
    box = f"{x0 - pad:g} {-y1 - pad:g} {x1 - x0 + 2 * pad:g} {y1 - y0 + 2 * pad:g}"
    return (
        f'<svg id="{ident}" class="zoom" viewBox="{box}" xmlns="http://www.w3.org/2000/svg">'
        f'<g transform="scale(1,-1)">{body}{_singular_nodes(result)}</g></svg>'
    )


def _cells(mesh, quality) -> str:
    """One ``<polygon>`` per quad, filled by its scaled Jacobian, its measures in ``data-q``."""
    import matplotlib
    from matplotlib.colors import to_hex

    from quadblock.plotting.mesh import QUALITY_COLOURS

    name, low, high = QUALITY_COLOURS
    cmap = matplotlib.colormaps[name]
    sj = np.asarray(quality.scaled_jacobian)
    palette = [to_hex(cmap(t)) for t in np.linspace(0.0, 1.0, 64)]
    shade = np.clip(np.round((sj - low) / (high - low) * 63), 0, 63).astype(int)
    xy = _coordinates(mesh.points, _digits(float(np.ptp(mesh.points, axis=0).max())))
    rows = []
    for k, (quad, block) in enumerate(
        zip(mesh.quads.tolist(), mesh.block_ids.tolist(), strict=True)
    ):
        measures = (
            f"{k} {block} {sj[k]:.3f} {quality.min_angle[k]:.1f} {quality.aspect_ratio[k]:.2f}"
        )
        rows.append(
            f'<polygon points="{" ".join(xy[n] for n in quad)}" fill="{palette[shade[k]]}" '
            f'data-q="{measures}"/>'
        )
    return '<g stroke="#333" stroke-width="0.5">' + "".join(rows) + "</g>"


def _blocks(mesh) -> str:
    """One filled outline per block, from the mesh's own block borders."""
    import matplotlib
    from matplotlib.colors import to_hex

    colours = matplotlib.colormaps["Pastel1"]
    digits = _digits(float(np.ptp(mesh.points, axis=0).max()))
    rows = []
    for b, grid in enumerate(mesh.block_nodes):
        ring = np.concatenate([grid[0, :], grid[1:, -1], grid[-1, -2::-1], grid[-2::-1, 0]])
        points = " ".join(_coordinates(mesh.points[ring], digits))
        rows.append(
            f'<polygon class="block" points="{points}" fill="{to_hex(colours(b % colours.N))}" '
            f'stroke="#222" stroke-width="1.2">'
            f"<title>block {b}</title></polygon>"
        )
    return "<g>" + "".join(rows) + "</g>"


def _singular_nodes(result) -> str:
    """A circle at every interior node of valence other than 4, its valence in a tooltip."""
    quality, points = result.quality, result.mesh.points
    x0, y0, x1, y1 = bounds_of(result)
    radius = 0.008 * math.hypot(x1 - x0, y1 - y0)
    marks = []
    for node in np.flatnonzero(quality.interior & (quality.valence != 4)):
        valence = int(quality.valence[node])
        colour = SINGULAR_COLOURS.get(int(np.sign(4 - valence)), "#000")
        x, y = points[node]
        marks.append(
            f'<circle class="singular" cx="{x:g}" cy="{y:g}" r="{radius:g}" fill="{colour}" '
            f'stroke="#000" stroke-width="1">'
            f"<title>valence {valence} (index {4 - valence:+d})</title></circle>"
        )
    return "".join(marks)


def _histograms(quality) -> str:
    """The three quality histograms as inline SVG (matplotlib's own)."""
    from matplotlib.figure import Figure

    from quadblock.plotting.quality import draw_histograms

    fig = Figure(figsize=(13.0, 4.2))
    draw_histograms(fig.subplots(1, 3), quality)
    fig.tight_layout()
    buffer = io.StringIO()
    fig.savefig(buffer, format="svg")
    text = buffer.getvalue()
    return f'<div class="histograms">{text[text.index("<svg") :]}</div>'


def _figures_table(report: dict) -> str:
    """The report's counts, quality summary, stage times and notes as HTML tables."""
    counts = {k: report[k] for k in ("chi", "n_r", "blocks", "points", "quads")}
    counts["singularities"] = len(report["singularities"])
    sections = [
        ("Counts", counts),
        ("Quality", report["quality"]),
        ("Seconds", report["seconds"]),
    ]
    out = []
    for heading, values in sections:
        rows = "".join(
            f"<tr><th>{html.escape(str(k))}</th><td class='n'>{html.escape(_number(v))}</td></tr>"
            for k, v in values.items()
        )
        out.append(f"<h3>{heading}</h3><table>{rows}</table>")
    if report["notes"]:
        items = "".join(f"<li>{html.escape(n)}</li>" for n in report["notes"])
        out.append(f"<h3>Notes</h3><ul>{items}</ul>")
    return "\n".join(out)


def _number(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        return ", ".join(f"{k}: {v}" for k, v in value.items())
    return str(value)


def _json(data) -> str:
    """``data`` as JSON safe inside a ``<script>`` element (no ``</``)."""
    return json.dumps(data, default=float).replace("</", "<\\/")
