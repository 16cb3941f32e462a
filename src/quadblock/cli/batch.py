"""Mesh many geometry files at once on Dask: each case's outputs and report, and a results table.

INPUTS are geometry files, glob patterns (quoted: 'parts/*.dxf') or tables of cases: a .csv,
or a .json whose top level has a "cases" list, with the columns name, file, method and size
(file is required, relative to the table; empty cells take --method and --size). Each case's
meshes go to OUTDIR/NAME.EXT, one per --format (an OpenFOAM case to OUTDIR/NAME/NAME.foam),
its report to OUTDIR/NAME.report.json, and its row to OUTDIR/results.csv and
OUTDIR/results.parquet, rewritten as cases finish. A failing case is a row with its error and
does not stop the batch; a case past --timeout is cancelled; a case whose worker dies is run
once more. A rerun skips every case whose outputs are there from the same input file (by its
hash) and options. Without --scheduler, a local Dask cluster of --workers processes runs the
cases; with it, the cluster at that address does (it must see the same files). Needs
quadblock[batch].
"""

from __future__ import annotations

import argparse
import sys
import time

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, SpinnerColumn, TaskID, TextColumn

from quadblock.cli.common import add_method_arguments, positive_number, whole_number
from quadblock.cli.progress import terminal_bar
from quadblock.errors import OptionError


def format_list(text: str) -> tuple[str, ...]:
    """argparse type: comma-separated output formats by extension (``vtu,msh``)."""
    from quadblock.batching import format_kind

    formats = tuple(f.strip().lstrip(".") for f in text.split(",") if f.strip())
    if not formats:
        raise argparse.ArgumentTypeError("must name at least one format, as vtu,msh")
    for fmt in formats:
        try:
            format_kind(fmt)
        except OptionError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return formats


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help='geometry files, glob patterns or tables of cases (.csv, .json with "cases")',
    )
    add_method_arguments(parser, auto=True)
    parser.add_argument(
        "-o",
        "--output",
        default="batch",
        metavar="OUTDIR",
        help="folder of every case's outputs and of the results table (default: %(default)s)",
    )
    parser.add_argument(
        "--format",
        type=format_list,
        default=("vtu",),
        metavar="EXT[,EXT...]",
        help="mesh formats of each case, by extension: vtu, msh, inp, su2, p3d, cgns, foam, "
        "... (default: vtu)",
    )
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers",
        type=whole_number,
        default=None,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    cluster.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster of this scheduler, tcp://host:8786 "
        "(default: none, a local cluster)",
    )
    parser.add_argument(
        "--timeout",
        type=positive_number,
        default=None,
        metavar="S",
        help="cancel a case that runs longer than S seconds (default: no limit)",
    )


def run(args: argparse.Namespace) -> int:
    from quadblock.batching import (
        RESULTS_CSV,
        RESULTS_PARQUET,
        check_formats,
        check_outdir,
        collect_cases,
        dashboard_of,
        open_client,
        require_dask,
        run_cases,
    )

    require_dask()  # a missing extra is said before anything else is done
    cases = collect_cases(args.inputs, method=args.method, size=args.size)
    formats = check_formats(args.format)
    check_outdir(args.output, cases, formats)
    t0 = time.perf_counter()
    with open_client(workers=args.workers, scheduler=args.scheduler) as client:
        dashboard = dashboard_of(client)
        if dashboard and not args.quiet:
            print(f"dashboard: {dashboard}", file=sys.stderr)
        n_workers = len(client.scheduler_info().get("workers", {}))
        with BatchBar(len(cases), quiet=args.quiet, verbose=args.verbose) as bar:
            rows = run_cases(
                cases,
                client=client,
                outdir=args.output,
                formats=formats,
                timeout=args.timeout,
                progress=bar,
            )
    if args.quiet:
        return 0
    count = {s: sum(r.status == s for r in rows) for s in ("ok", "failed", "timeout")}
    resumed = sum(r.resumed for r in rows)
    print(
        f"batch: {len(rows)} cases: {count['ok']} ok ({resumed} from before), "
        f"{count['failed']} failed, {count['timeout']} timed out; "
        f"{time.perf_counter() - t0:.1f} s on {n_workers} worker(s)"
    )
    for row in rows:
        if row.status != "ok":
            print(f"  {row.status} {row.case}: {row.error}")
    print(f"  wrote {args.output}/{RESULTS_CSV}, {args.output}/{RESULTS_PARQUET}")
    return 0


class BatchBar:
    """A batch's progress callback: a bar on stderr (cases done, failed, rate, ETA).

    The rate and the ETA count only the cases run now, not those resumed from before. On a
    terminal only; ``verbose`` adds a line per finished case, on a terminal or not.
    """

    def __init__(self, total: int, *, quiet=False, verbose=False, stream=None, terminal=None):
        self.verbose = verbose and not quiet
        self.console = Console(file=stream or sys.stderr, force_terminal=terminal)
        self._progress = terminal_bar(
            self.console,
            SpinnerColumn(),
            TextColumn("batch"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[failed]} failed, {task.fields[rate]}, {task.fields[eta]}"),
            quiet=quiet,
        )
        self.total = total
        self._task: TaskID | None = None
        self._start = time.monotonic()

    def __enter__(self) -> BatchBar:
        if self._progress is not None:
            self._progress.start()
            self._task = self._progress.add_task(
                "batch", total=self.total, failed=0, rate="-", eta="eta -"
            )
        return self

    def __exit__(self, *exc) -> None:
        if self._progress is not None:
            self._progress.stop()

    def fields(self, event) -> dict:
        """The bar's figures after ``event``: failed, rate (cases/s) and ETA of those run now."""
        run = event.done - event.resumed
        elapsed = time.monotonic() - self._start
        rate = run / elapsed if run and elapsed > 0 else 0.0
        left = event.total - event.done
        eta = f"eta {left / rate:.0f} s" if rate > 0 else "eta -"
        return {"failed": event.failed, "rate": f"{rate:.2f} cases/s", "eta": eta}

    def __call__(self, event) -> None:
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, completed=event.done, **self.fields(event))
        if self.verbose:
            row = event.row
            what = "resumed" if row.resumed else f"{row.status} in {row.seconds:.2f} s"
            self.console.print(
                f"  {event.done}/{event.total} {row.case}: {what}", highlight=False, markup=False
            )
