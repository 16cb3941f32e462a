"""Benchmark: CPU seconds of the mesh stages that scale with the boundary (issue 20).

Not part of the test suite. Run ``PYTHONPATH=src .venv/bin/python bench/bench_mesh_checks.py``
from the repository root (``--segments 1000`` for a smaller outline). The outline is
``bench_big_outline.py``'s wavy star of ``N`` segments; its fallback layout is made once, then
``Domain.area`` (on a fresh domain), the transfinite mesh and the mesh check are timed by
``time.process_time`` (CPU seconds: the machine it runs on may be shared).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _cpu(fn):
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def main(argv=None) -> int:
    from bench_big_outline import wavy

    from quadblock.layout import fallback_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import layout_singularities
    from quadblock.meshing.transfinite import transfinite_mesh
    from quadblock.meshing.validate import validate_mesh
    from quadblock.pipeline import resolve_size
    from quadblock.readers.json_format import domains_from_dict

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=10_000)
    args = parser.parse_args(argv)
    outline = wavy(args.segments)
    (fresh,) = domains_from_dict(outline)
    _, area = _cpu(lambda: fresh.area)
    (domain,) = domains_from_dict(outline)
    size = resolve_size(domain, None)
    layout, intervals = fallback_attempt(
        domain, size, method="ma", reason="bench", assign=assign_intervals
    )
    mesh, tfi = _cpu(lambda: transfinite_mesh(layout, intervals))
    singular = layout_singularities(layout, mesh)
    _, check = _cpu(lambda: validate_mesh(mesh, domain, singular, size=size))
    row = {"segments": args.segments, "quads": mesh.n_quads, "area": area}
    print(json.dumps(row | {"transfinite": tfi, "validation": check}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
