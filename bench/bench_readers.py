"""Reader speed: a DXF of 100,000 entities, 10,000 holes, a 200,000-segment outline.

Run: ``PYTHONPATH=src python bench/bench_readers.py [--entities N] [--only-dxf]``. Each figure
is the best of ``--repeat`` runs of :func:`quadblock.read` on a file written once with ezdxf or
json; the DXF read is also split into ezdxf's parse and quadblock's part, each timed with
Python's garbage collector on and paused. The figures go in docs/benchmarks.md ("Readers").

The DXF is a plate of 100 x 100 cells: each cell a square hole of 4 LINEs (the chaining
path), every tenth cell a CIRCLE instead, and construction lines on their own layer that the
reader leaves out (one warning), so that every stage of the DXF reader is measured.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
import warnings
from pathlib import Path

import ezdxf

from quadblock.readers import dxf, read


def write_dxf(path: Path, entities: int) -> int:
    """A plate with square holes of 4 LINEs (and circles); returns the entity count."""
    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    cells = max(1, int(math.sqrt(entities / 4.0)))
    size = float(cells)
    outline = [(0, 0), (size, 0), (size, size), (0, size)]
    msp.add_lwpolyline(outline, close=True, dxfattribs={"layer": "outline"})
    count = 1
    for i in range(cells):
        for j in range(cells):
            if (i * cells + j) % 10 == 9:
                msp.add_circle((i + 0.5, j + 0.5), 0.3, dxfattribs={"layer": "holes"})
                msp.add_line((i + 0.5, j + 0.5), (i + 0.6, j + 0.6), dxfattribs={"layer": "axes"})
                count += 2
                continue
            p = [(i + 0.2, j + 0.2), (i + 0.8, j + 0.2), (i + 0.8, j + 0.8), (i + 0.2, j + 0.8)]
            for k in range(4):
                msp.add_line(p[k], p[(k + 1) % 4], dxfattribs={"layer": "holes"})
            count += 4
    doc.saveas(path)
    return count


def write_holes(path: Path, holes: int) -> None:
    m = math.ceil(math.sqrt(holes))
    rings = []
    for k in range(holes):
        i, j = divmod(k, m)
        rings.append(
            [[i + 0.3, j + 0.3], [i + 0.3, j + 0.7], [i + 0.7, j + 0.7], [i + 0.7, j + 0.3]]
        )
    path.write_text(json.dumps({"outer": [[0, 0], [m, 0], [m, m], [0, m]], "holes": rings}))


def write_outline(path: Path, segments: int) -> None:
    ring = [
        [math.cos(2 * math.pi * k / segments), math.sin(2 * math.pi * k / segments)]
        for k in range(segments)
    ]
    path.write_text(json.dumps({"outer": ring}))


def best_of(path: Path, repeat: int) -> str:
    """Best wall-clock and CPU seconds of ``repeat`` reads (CPU time is what a loaded
    machine's other processes do not inflate)."""
    wall = cpu = math.inf
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            read(path)
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return f"{wall:.2f} s wall, {cpu:.2f} s CPU"


def _cpu(work) -> float:
    start = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        work()
    return time.process_time() - start


def dxf_parts(path: Path, repeat: int) -> list[str]:
    """CPU seconds of ezdxf's parse alone and of quadblock's part alone (the document parsed
    once), each with the garbage collector on (as before) and paused (as ``read_dxf`` runs
    them), alternated in one run so that the machine's load weighs on both alike."""
    doc = ezdxf.readfile(path)
    work = {
        "ezdxf.readfile": lambda: ezdxf.readfile(path),
        "quadblock's part": lambda: dxf.domains_of(doc, path),
    }
    best = {(name, mode): math.inf for name in work for mode in ("on", "paused")}
    for _ in range(repeat):
        for name, run in work.items():
            best[name, "on"] = min(best[name, "on"], _cpu(run))
            with dxf._collector_paused():
                best[name, "paused"] = min(best[name, "paused"], _cpu(run))
    return [
        f"  {name}: {best[name, 'on']:.2f} s CPU with the collector on,"
        f" {best[name, 'paused']:.2f} s paused"
        for name in work
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--entities", type=int, default=100_000)
    parser.add_argument("--holes", type=int, default=10_000)
    parser.add_argument("--segments", type=int, default=200_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--only-dxf", action="store_true", help="skip the two JSON files")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        dxf_file = Path(folder) / "plate.dxf"
        count = write_dxf(dxf_file, args.entities)
        print(f"DXF, {count:,} entities: {best_of(dxf_file, args.repeat)}")
        for line in dxf_parts(dxf_file, args.repeat):
            print(line)
        if args.only_dxf:
            return
        holes = Path(folder) / "holes.json"
        write_holes(holes, args.holes)
        print(f"JSON, {args.holes:,} holes: {best_of(holes, args.repeat)}")
        outline = Path(folder) / "outline.json"
        write_outline(outline, args.segments)
        print(f"JSON, {args.segments:,}-segment outline: {best_of(outline, args.repeat)}")


if __name__ == "__main__":
    main()
