"""Many meshes at once: a batch of cases on Dask (``dask.distributed``), one row per case.

A *case* is a geometry file and its options (:class:`Case`); cases come from files, globs, or
a CSV/JSON table (:func:`collect_cases`). :func:`run_case` meshes one case on a worker and
writes its outputs and its report all together or not at all; whatever happens, it returns a
:class:`CaseRow`: a failing case (bad input or a bug) is a row with its error, never the end of
the batch. :func:`run_cases` drives a Dask client: it submits every case not already done,
takes the rows as they finish (``as_completed``), cancels a case that runs past ``timeout``,
and rewrites the results table (``results.csv`` and ``results.parquet``) as it goes. A worker
that dies mid-case is replaced by its nanny and the case is tried once more (the scheduler's
``allowed-failures`` of the cluster :func:`open_client` starts; a cluster of one's own keeps its
own setting).

A rerun is resumable: a case whose report holds the same input hash (sha256 of the file) and
options hash as now, and whose outputs are all there, is not run again (its row comes back from
the report, ``resumed`` true). Since a case's outputs and report are renamed into place
together, a batch killed at any moment loses only the cases that were running.

Beside quadblock's own modules, only the standard library is imported at the top: ``dask``,
``pandas`` and ``pyarrow`` (the ``batch`` extra) are imported where they are used, and
:func:`require_dask` checks them before any work.
"""

from __future__ import annotations

import csv
import glob
import hashlib
import json
import logging
import math
import os
import shutil
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any
from uuid import uuid4

from quadblock.errors import InputError, MissingDependencyError, OptionError, QuadblockWarning
from quadblock.io import write
from quadblock.options import MAX_ELEMENTS, check_options
from quadblock.regions import method_of
from quadblock.writers import atomic_path
from quadblock.writers.registry import FORMATS, format_of, require
from quadblock.writers.transaction import transaction

#: The results table's files, in the output folder.
RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"

#: The columns a table of cases may have. Issue 14 (sizes per patch, boundary layers) adds its
#: options here and as fields of :class:`Case`; the options hash follows by itself.
CASE_COLUMNS = ("name", "file", "method", "size")

#: The Dask event topic on which a case tells the driver that it started, and where.
STARTED_TOPIC = "quadblock-batch-started"

#: How long (seconds) the driver waits between looks at the cluster when nothing finished:
#: short beside a case (0.1-10 s), long enough to cost nothing.
POLL_SECONDS = 0.02

#: At most this often (seconds) the results table is rewritten while cases finish; once more
#: at the end. Each rewrite syncs two files: writing after every one of 500 quick cases would
#: cost the driver more than the cases' scheduling.
TABLE_EVERY_SECONDS = 0.5

#: How long (seconds) to try to reach a scheduler given by its address.
CONNECT_SECONDS = 10

#: How long (seconds) a cluster may have no worker before the cases left are failed rows:
#: long beside a worker's restart (2-20 s on a loaded machine).
NO_WORKER_SECONDS = 120

#: How many times a case may be on a worker that dies (the scheduler's ``allowed-failures``
#: of the cluster :func:`open_client` starts): once, then it is a row of its own.
ALLOWED_FAILURES = 1

#: A file whose modification time is this close (seconds) before the batch's start counts as
#: written by the batch: file systems round times (FAT and some network mounts to 2 s).
MTIME_SLACK_SECONDS = 2.0


@dataclass(frozen=True)
class Case:
    """One case of a batch: a geometry file and the options it is meshed with.

    Attributes
    ----------
    name : str
        Unique in the batch; its outputs are ``OUTDIR/<name>.<ext>``, its report
        ``OUTDIR/<name>.report.json``.
    file : Path
    method : {"auto", "ma", "offset"}
    size : float or None
        Target element size (None: the domain's diagonal / 40).

    Every field but ``name`` and ``file`` is an option of :func:`quadblock.mesh` and goes into
    the options hash. Issue 14's sizes per patch and layers join as fields here (and
    :data:`CASE_COLUMNS`).
    """

    name: str
    file: Path
    method: str = "auto"
    size: float | None = None

    def options(self) -> dict:
        """The meshing options: every field but ``name`` and ``file``."""
        return {
            f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("name", "file")
        }


def options_hash(case: Case) -> str:
    """sha256 of the case's options (and the limits every case is meshed under), as JSON."""
    options = {**case.options(), "max_elements": MAX_ELEMENTS}
    return hashlib.sha256(json.dumps(options, sort_keys=True).encode()).hexdigest()


def input_hash(path: str | os.PathLike) -> str:
    """sha256 of the file's bytes, or ``""`` when it cannot be read (the case then runs and
    says why)."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                digest.update(chunk)
    except OSError:
        return ""
    return digest.hexdigest()


@dataclass(frozen=True)
class CaseRow:
    """One row of the results table: what became of one case.

    Attributes
    ----------
    case, file, method : str
        The case's name, file and requested method.
    size : float or None
        The requested size (None: the default).
    status : {"ok", "failed", "timeout"}
    error : str
        One line: why the case failed or was cancelled; empty when ok.
    quads, blocks : int or None
    method_used : str
        The method the mesh came from (``ma``, ``offset+fallback``, ...).
    sj_min, sj_avg, sj_pct_above_095, min_angle_min, aspect_ratio_max : float or None
        The quality figures (scaled Jacobian, minimum angle in degrees, aspect ratio).
    seconds : float
        The case's wall time on its worker, writing included (up to the cancellation for a
        timeout; the row in the case's report is the time before its writing).
    worker : str
        The address of the worker that ran it (``local`` outside a cluster).
    attempts : int
        How many times a worker started it (2: its first worker died).
    resumed : bool
        Taken from an earlier run's report, not run again.
    warnings : str
        quadblock's warnings about the input (a stroke ignored, ...), `` | `` between them.
    input_hash, options_hash : str
    """

    case: str
    file: str
    method: str
    size: float | None
    status: str
    error: str = ""
    quads: int | None = None
    blocks: int | None = None
    method_used: str = ""
    sj_min: float | None = None
    sj_avg: float | None = None
    sj_pct_above_095: float | None = None
    min_angle_min: float | None = None
    aspect_ratio_max: float | None = None
    seconds: float = 0.0
    worker: str = ""
    attempts: int = 1
    resumed: bool = False
    warnings: str = ""
    input_hash: str = ""
    options_hash: str = ""

    @classmethod
    def of(cls, case: Case, status: str, **figures) -> CaseRow:
        """A row for ``case`` with its hashes."""
        return cls(
            case=case.name,
            file=str(case.file),
            method=case.method,
            size=case.size,
            status=status,
            input_hash=figures.pop("input_hash", None) or input_hash(case.file),
            options_hash=options_hash(case),
            **figures,
        )


@dataclass(frozen=True)
class BatchProgress:
    """What a batch's ``progress=`` callback is told as each case finishes (or is resumed).

    Attributes
    ----------
    total, done, failed : int
        Cases in the batch, finished so far (resumed ones included), failed or timed out so far.
    resumed : int
        Of ``done``, those taken from an earlier run.
    row : CaseRow
        The case that just finished.
    """

    total: int
    done: int
    failed: int
    resumed: int
    row: CaseRow


# -- cases ----------------------------------------------------------------------------------


def collect_cases(
    inputs: Sequence[str | os.PathLike | Case],
    *,
    method: str = "auto",
    size: float | None = None,
) -> list[Case]:
    """The cases of ``inputs``: files, glob patterns, tables of cases (or :class:`Case`\\ s).

    A ``.csv`` file, or a ``.json`` file whose top level is an object with a ``"cases"`` list,
    is a table: one case per row, with the columns of :data:`CASE_COLUMNS` (``file`` required,
    relative to the table's folder; an empty ``method`` or ``size`` takes ``method`` and
    ``size``). Any other file is a geometry file meshed with ``method`` and ``size``. Names are
    the files' stems, made unique (``plate``, ``plate-2``) in the order given.

    Raises
    ------
    InputError
        No inputs, a pattern that matches nothing, a file that does not exist, a table that
        cannot be read, has an unknown column or a bad value (naming its file and line).
    OptionError
        A bad ``method`` or ``size``.
    """
    check_options(method=method, size=size)
    if not inputs:
        raise InputError("inputs: no cases given (files, glob patterns or a table of cases)")
    cases: list[Case] = []
    for given in inputs:
        if isinstance(given, Case):
            cases.append(given)
            continue
        text = os.fspath(given)
        paths = sorted(glob.glob(text, recursive=True)) if glob.has_magic(text) else [text]
        if not paths:
            raise InputError(f"{text}: no file matches this pattern")
        for path in map(Path, paths):
            if not path.exists():
                raise InputError(f"{path}: no such file")
            rows = _table_rows(path)
            if rows is None:
                cases.append(Case(path.stem, path, method, size))
            else:
                cases += [_case_of_row(row, path, n, method, size) for n, row in rows]
    return _named(cases)


def _table_rows(path: Path) -> list[tuple[int, dict]] | None:
    """The rows (with their line or index) of a table of cases; None for a geometry file."""
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            with open(path, newline="", encoding="utf-8-sig") as f:
                reader = csv.DictReader(f)
                rows = [(reader.line_num, dict(row)) for row in reader]
                columns = reader.fieldnames or []
        elif suffix == ".json":
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError):
                return None  # a broken geometry file: its case says what is wrong
            if not (isinstance(data, dict) and "cases" in data):
                return None  # a geometry document
            if not isinstance(data["cases"], list) or not all(
                isinstance(c, dict) for c in data["cases"]
            ):
                raise InputError(f"{path}: 'cases' must be a list of objects")
            rows = list(enumerate(data["cases"], 1))
            columns = list(dict.fromkeys(k for _, c in rows for k in c))
        else:
            return None
    except (OSError, UnicodeDecodeError, csv.Error, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not a readable table of cases ({exc})") from exc
    unknown = [c for c in columns if c not in CASE_COLUMNS]
    if unknown or "file" not in columns:
        what = f"unknown column {unknown[0]!r}" if unknown else "no 'file' column"
        raise InputError(f"{path}: {what} (a table of cases has {', '.join(CASE_COLUMNS)})")
    if not rows:
        raise InputError(f"{path}: the table has no cases")
    return rows


def _case_of_row(row: dict, table: Path, line: int, method: str, size: float | None) -> Case:
    """The case of one table row; empty cells take the batch's own options."""
    where = f"{table}:{line}" if table.suffix.lower() == ".csv" else f"{table}: case {line}"

    def cell(name):
        value = row.get(name)
        return None if value is None or (isinstance(value, str) and not value.strip()) else value

    if cell("file") is None:
        raise InputError(f"{where}: the case has no file")
    file = Path(str(cell("file")).strip())
    file = file if file.is_absolute() else table.parent / file
    own_size = cell("size")
    if own_size is not None:
        try:
            own_size = float(own_size)
        except (TypeError, ValueError):
            own_size = math.nan  # check_options names it
    own_method = str(cell("method")).strip() if cell("method") is not None else method
    try:
        check_options(method=own_method, size=own_size)
    except OptionError as exc:
        raise InputError(f"{where}: {exc}") from exc
    name = str(cell("name")).strip() if cell("name") is not None else file.stem
    if Path(name).name != name or name.startswith("."):
        raise InputError(f"{where}: name {name!r} must be a plain file name (it names outputs)")
    return Case(name, file, own_method, size if own_size is None else own_size)


def _named(cases: list[Case]) -> list[Case]:
    """``cases`` with unique names: a second ``plate`` becomes ``plate-2``, in order."""
    seen: Counter = Counter()
    taken = {c.name for c in cases}
    out = []
    for case in cases:
        seen[case.name] += 1
        name = case.name
        if seen[case.name] > 1:
            k = seen[case.name]
            while f"{case.name}-{k}" in taken:
                k += 1
            name = f"{case.name}-{k}"
            taken.add(name)
        out.append(replace(case, name=name))
    return out


# -- outputs --------------------------------------------------------------------------------


def format_kind(fmt: str) -> str:
    """The writer's format of output extension ``fmt`` (``msh`` -> ``gmsh``).

    Raises
    ------
    OptionError
        An extension no writer knows, listing the known ones.
    """
    try:
        return format_of(_output_path(Path("case"), "case", fmt))
    except OptionError:
        known = ", ".join(e.lstrip(".") for endings in FORMATS.values() for e in endings)
        raise OptionError(f"{fmt!r}: no mesh writer (known: {known}, foam)") from None


def check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    """The output formats, by extension (``vtu``, ``msh``, ``inp``, ``foam``, ...), checked.

    Raises
    ------
    OptionError
        No format, or one no writer knows.
    MissingDependencyError
        A format whose optional package is not installed.
    """
    formats = tuple(f.strip().lstrip(".") for f in formats if f.strip())
    if not formats:
        raise OptionError("formats must name at least one output format (vtu, msh, ...)")
    for fmt in formats:
        try:
            require(format_kind(fmt))
        except OptionError as exc:
            raise OptionError(f"formats: {exc}") from None
    return formats


def _output_path(outdir: Path, name: str, fmt: str) -> Path:
    # An OpenFOAM case is a folder of its own: one per case, not one for the batch.
    if fmt == "foam":
        return outdir / name / f"{name}.foam"
    return outdir / f"{name}.{fmt}"


def output_paths(outdir: str | os.PathLike, name: str, formats: Sequence[str]) -> list[Path]:
    """The mesh files of case ``name`` in ``outdir``, one per format."""
    return [_output_path(Path(outdir), name, fmt) for fmt in formats]


def report_path(outdir: str | os.PathLike, name: str) -> Path:
    """The report of case ``name``: its run's report, and its row under ``"batch"``."""
    return Path(outdir) / f"{name}.report.json"


def finished_row(
    case: Case, *, outdir: str | os.PathLike, formats: Sequence[str]
) -> CaseRow | None:
    """The row of an earlier run of ``case`` whose outputs are all there and whose input and
    options hashes match today's; None when the case has to run."""
    try:
        stored = json.loads(report_path(outdir, case.name).read_text(encoding="utf-8"))["batch"]
        row = CaseRow(**stored)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if row.status != "ok" or row.options_hash != options_hash(case):
        return None
    if row.input_hash != input_hash(case.file):
        return None
    if not all(p.exists() for p in output_paths(outdir, case.name, formats)):
        return None
    return replace(row, resumed=True)


# -- one case -------------------------------------------------------------------------------


class CaseTimeout(Exception):
    """A case ran past its time: raised at the next stage of its run, which then stops."""


def _deadline(start: float, timeout: float | None) -> Callable | None:
    """A progress callback that stops the run at its next stage once ``timeout`` is past:
    a thread cannot be killed, and a worker without a nanny cannot be restarted."""
    if timeout is None:
        return None

    def check(event) -> None:
        if time.perf_counter() - start > timeout:
            raise CaseTimeout(f"ran past the timeout of {timeout:g} s")

    return check


def _worker_address() -> str:
    """The address of the Dask worker running this, or ``local`` outside one."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "local"


def _tell_started(case: Case, worker: str) -> None:
    if worker == "local":
        return
    from distributed import get_worker

    get_worker().log_event(STARTED_TOPIC, {"case": case.name, "worker": worker})


def run_case(
    case: Case, *, outdir: str | os.PathLike, formats: Sequence[str], timeout: float | None = None
) -> CaseRow:
    """Mesh ``case``, write its outputs and report together, and return its row.

    Never raises for the case's own sake: bad input, a failed check or a bug is a row with
    status ``failed`` and the error's line; a run past ``timeout`` seconds (checked at each
    stage) is a row with status ``timeout`` and nothing written.
    """
    from quadblock.pipeline import mesh

    start = time.perf_counter()
    worker = _worker_address()
    _tell_started(case, worker)
    digest = input_hash(case.file)
    common = {"worker": worker, "input_hash": digest}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = mesh(case.file, progress=_deadline(start, timeout), **case.options())
        # Only quadblock's own warnings are news; on a worker, Python's would go to its stderr.
        said = [str(w.message) for w in caught if issubclass(w.category, QuadblockWarning)]
        common["warnings"] = " | ".join(dict.fromkeys(said))
        check = _deadline(start, timeout)
        if check is not None:
            check(None)  # not one file once the time is past
        row = CaseRow.of(case, "ok", **_figures(result), **common)
        row = replace(row, seconds=time.perf_counter() - start)
        _write_case(result, row, outdir=Path(outdir), formats=formats)
        row = replace(row, seconds=time.perf_counter() - start)  # the writing too, now done
    except CaseTimeout as exc:
        row = CaseRow.of(case, "timeout", error=str(exc), **common)
        return replace(row, seconds=time.perf_counter() - start)
    except Exception as exc:  # a failing case is a row of the table, never the batch's end
        kind = "" if isinstance(exc, InputError) else f"{type(exc).__name__}: "
        error = (kind + str(exc)).splitlines()[0] if str(exc) else type(exc).__name__
        row = CaseRow.of(case, "failed", error=error, **common)
        row = replace(row, seconds=time.perf_counter() - start)
        _write_failure(row, outdir=Path(outdir))
    return row


def _figures(result) -> dict:
    """The row's figures of a meshed domain (or of every region of one)."""
    s = result.quality.summary()
    return {
        "quads": int(result.mesh.n_quads),
        "blocks": int(result.mesh.n_blocks),
        "method_used": method_of(result),
        "sj_min": float(s["scaled_jacobian_min"]),
        "sj_avg": float(s["scaled_jacobian_avg"]),
        "sj_pct_above_095": float(s["scaled_jacobian_pct_above_0.95"]),
        "min_angle_min": float(s["min_angle_min"]),
        "aspect_ratio_max": float(s["aspect_ratio_max"]),
    }


def _write_report(path: Path, data: dict) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def _write_case(result, row: CaseRow, *, outdir: Path, formats: Sequence[str]) -> None:
    """Every output of the case and its report, renamed into place together."""
    with transaction():
        for path in output_paths(outdir, row.case, formats):
            write(path, result)
        _write_report(report_path(outdir, row.case), {**result.report(), "batch": asdict(row)})


def _write_failure(row: CaseRow, *, outdir: Path) -> None:
    """The report of a failed case: its row, so that the report never tells of an older run."""
    try:
        _write_report(report_path(outdir, row.case), {"batch": asdict(row)})
    except OSError:
        pass  # the row in the table still says what failed


# -- the results table ----------------------------------------------------------------------


def results_frame(rows: Sequence[CaseRow]):
    """The rows as a pandas DataFrame, a column per :class:`CaseRow` field."""
    import pandas as pd

    columns = [f.name for f in fields(CaseRow)]
    frame = pd.DataFrame([asdict(r) for r in rows], columns=columns)
    return frame.astype({"quads": "Int64", "blocks": "Int64", "size": "float64"})


def write_results(rows: Sequence[CaseRow], outdir: str | os.PathLike) -> None:
    """``results.csv`` and ``results.parquet`` in ``outdir``, replaced together."""
    frame = results_frame(rows)
    with transaction():
        with atomic_path(Path(outdir) / RESULTS_CSV) as tmp:
            frame.to_csv(tmp, index=False)
        with atomic_path(Path(outdir) / RESULTS_PARQUET) as tmp:
            frame.to_parquet(tmp, index=False, engine="pyarrow")


# -- on Dask --------------------------------------------------------------------------------


def require_dask() -> None:
    """Import what a batch needs beyond the core install, or say what to install.

    Raises
    ------
    MissingDependencyError
        Naming the ``batch`` extra.
    """
    try:
        import distributed  # noqa: F401
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError(
            f"a batch needs dask.distributed, pandas and pyarrow ({exc.name or exc} is "
            "missing): pip install 'quadblock[batch]'"
        ) from exc


@contextmanager
def open_client(*, workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """A Dask client: on the scheduler at address ``scheduler``, or on a local cluster of
    ``workers`` processes (default: one per core), one thread each, closed at the end.

    Raises
    ------
    OptionError
        ``workers`` under 1, or given with ``scheduler``.
    InputError
        When the scheduler cannot be reached, naming its address.
    """
    require_dask()
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise OptionError("workers is the size of a local cluster: not with scheduler")
        try:
            client = Client(scheduler, timeout=CONNECT_SECONDS)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"scheduler {scheduler}: cannot connect ({exc})") from exc
        with client:
            yield client
        return
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise OptionError(f"workers must be a whole number from 1, not {workers!r}")
    from quadblock.batch_worker import LocalWorkerSetup, quiet_dask_logs

    config = {"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}
    with quiet_dask_logs():  # the scheduler runs in this process
        with dask.config.set(config), warnings.catch_warnings():
            # "Port 8787 is already in use": another one is taken, and dashboard_of tells which.
            warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,  # quadblock's stages hold the GIL: processes, not threads
                processes=True,
                host="127.0.0.1",
                silence_logs=logging.CRITICAL,
            )
        with cluster, Client(cluster) as client:
            client.register_plugin(LocalWorkerSetup())  # on replaced workers too
            yield client


def dashboard_of(client) -> str | None:
    """The address of the cluster's dashboard, or None when it has none (no bokeh)."""
    try:
        services = client.scheduler_info().get("services", {})
    except (OSError, TimeoutError):
        return None
    return client.dashboard_link if "dashboard" in services else None


class _Table:
    """The rows so far, told to ``progress`` and written to the results table, at most every
    :data:`TABLE_EVERY_SECONDS`."""

    def __init__(self, cases: Sequence[Case], outdir: Path, progress) -> None:
        self.order = [c.name for c in cases]
        self.rows: dict[str, CaseRow] = {}
        self.outdir = outdir
        self.progress = progress
        self.written = -math.inf
        self.changed = False

    def add(self, row: CaseRow) -> None:
        self.rows[row.case] = row
        self.changed = True
        if self.progress is not None:
            rows = self.rows.values()
            self.progress(
                BatchProgress(
                    total=len(self.order),
                    done=len(self.rows),
                    failed=sum(r.status != "ok" for r in rows),
                    resumed=sum(r.resumed for r in rows),
                    row=row,
                )
            )

    def ordered(self) -> list[CaseRow]:
        return [self.rows[n] for n in self.order if n in self.rows]

    def flush(self, *, force: bool = False) -> None:
        now = time.monotonic()
        if self.changed and (force or now - self.written >= TABLE_EVERY_SECONDS):
            write_results(self.ordered(), self.outdir)
            self.written, self.changed = now, False


def run_cases(
    cases: Sequence[Case],
    *,
    client,
    outdir: str | os.PathLike,
    formats: Sequence[str] = ("vtu",),
    timeout: float | None = None,
    progress: Callable[[BatchProgress], None] | None = None,
) -> list[CaseRow]:
    """Run every case not done before on ``client``'s cluster; return the rows in case order.

    The results table in ``outdir`` is rewritten as cases finish. A case past ``timeout``
    seconds from its start on a worker is cancelled and its row says so; its worker, if a
    nanny keeps it, is restarted (the only way to stop a computation in a worker). A case whose
    workers died more often than the scheduler allows is a failed row.
    """
    from distributed import as_completed

    # Absolute paths: a worker of a cluster started elsewhere has its own working folder.
    outdir = Path(outdir).absolute()
    cases = [replace(case, file=Path(case.file).absolute()) for case in cases]
    since = time.time()
    outdir.mkdir(parents=True, exist_ok=True)  # not by every case's first output at once
    table = _Table(cases, outdir, progress)
    todo = []
    for case in cases:
        row = finished_row(case, outdir=outdir, formats=formats)
        if row is None:
            todo.append(case)
        else:
            table.add(row)
    started: dict[str, tuple[float, str]] = {}
    attempts: Counter = Counter()

    def on_started(event) -> None:  # runs on the client's event loop thread
        _, message = event
        started[message["case"]] = (time.monotonic(), message["worker"])
        attempts[message["case"]] += 1

    client.subscribe_topic(STARTED_TOPIC, on_started)
    try:
        options = {"outdir": str(outdir), "formats": tuple(formats), "timeout": timeout}
        futures = {
            client.submit(
                run_case, case, **options, key=f"quadblock-{case.name}-{uuid4().hex}"
            ): case
            for case in todo
        }
        finished = as_completed(futures)
        workers = _Workers(client)
        while not finished.is_empty():
            ready = finished.next_batch(block=False)
            for future in ready:
                case = futures[future]
                if case.name not in table.rows:  # not timed out meanwhile
                    table.add(replace(_row_of(future, case), attempts=max(attempts[case.name], 1)))
            if timeout is not None:
                _cancel_late(futures, started, table, client=client, timeout=timeout)
            if workers.gone():
                _give_up(futures, table, f"no worker in the cluster for {NO_WORKER_SECONDS:g} s")
            table.flush()
            if not ready:
                time.sleep(POLL_SECONDS)
        _retract_timed_out(table.ordered(), outdir=outdir, formats=formats, since=since)
    finally:
        client.unsubscribe_topic(STARTED_TOPIC)
        table.flush(force=True)  # on Ctrl-C too: the rows so far are kept
    return table.ordered()


def _retract_timed_out(
    rows: Sequence[CaseRow], *, outdir: Path, formats: Sequence[str], since: float
) -> None:
    """Remove what a timed-out case wrote in this batch, and leave its timeout report.

    A case cancelled for its time can still finish writing between its cancel and its
    worker's restart; its row says ``timeout``, so its outputs must not be there (nor a report
    that a rerun would resume as done). Files older than the batch are another run's.
    """
    for row in rows:
        if row.status != "timeout":
            continue
        for path in [*output_paths(outdir, row.case, formats), report_path(outdir, row.case)]:
            try:
                if path.stat().st_mtime < since - MTIME_SLACK_SECONDS:
                    continue
            except FileNotFoundError:
                continue
            if path.suffix == ".foam":  # the marker of a case folder of its own
                shutil.rmtree(path.parent, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        _write_failure(row, outdir=outdir)


class _Workers:
    """Whether the cluster has had no worker for :data:`NO_WORKER_SECONDS`: its cases would
    wait for ever (a nanny can close for good when it restarts its worker, dask/distributed
    issue 7312). Asked at most once a second."""

    def __init__(self, client) -> None:
        self.client = client
        self.asked = -math.inf
        self.last_seen = time.monotonic()

    def gone(self) -> bool:
        now = time.monotonic()
        if now - self.asked < 1:
            return False
        self.asked = now
        if self.client.scheduler_info().get("workers"):
            self.last_seen = now
        return now - self.last_seen > NO_WORKER_SECONDS


def _give_up(futures: Mapping, table: _Table, why: str) -> None:
    """Cancel every case without a row, each a failed row saying ``why``."""
    for future, case in futures.items():
        if case.name not in table.rows:
            future.cancel()
            table.add(CaseRow.of(case, "failed", error=why))


def _row_of(future, case: Case) -> CaseRow:
    """The row of a finished future: its result, or the error that the task itself raised."""
    if future.status == "finished":
        return future.result()
    if future.status == "cancelled":  # by the scheduler or a closing client, not by a timeout
        return CaseRow.of(case, "failed", error="cancelled by the cluster")
    exc = future.exception()
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        error = "every worker that ran it died (KilledWorker)"
    else:
        error = f"{type(exc).__name__}: {exc}".splitlines()[0]
    return CaseRow.of(case, "failed", error=error)


def _cancel_late(futures: Mapping, started: Mapping, table: _Table, *, client, timeout) -> None:
    """Cancel every running case past ``timeout``, with its row; restart its worker."""
    now = time.monotonic()
    restart = []
    for future, case in futures.items():
        if case.name in table.rows or case.name not in started or future.done():
            continue
        since, worker = started[case.name]
        if now - since <= timeout:
            continue
        future.cancel()
        error = f"cancelled: ran past the timeout of {timeout:g} s"
        table.add(CaseRow.of(case, "timeout", error=error, seconds=now - since, worker=worker))
        restart.append(worker)
    if restart:
        nannies = client.scheduler_info().get("workers", {})
        kept = [w for w in restart if (nannies.get(w) or {}).get("nanny")]
        if kept:
            client.restart_workers(kept, raise_for_error=False)


def batch(
    cases,
    *,
    outdir: str | os.PathLike,
    method: str = "auto",
    size: float | None = None,
    formats: Sequence[str] = ("vtu",),
    timeout: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    progress: Callable[[BatchProgress], None] | None = None,
):
    """Mesh many cases on Dask; return the results table as a pandas DataFrame.

    Parameters
    ----------
    cases : sequence of str, PathLike or Case
        Geometry files, glob patterns, tables of cases (:func:`collect_cases`).
    outdir : str or PathLike
        Where each case's outputs (``<name>.<format>``), its report and the results table
        (``results.csv``, ``results.parquet``) go.
    method, size
        The options of cases that do not give their own (:func:`quadblock.mesh`).
    formats : sequence of str
        Output formats by extension: ``vtu``, ``msh``, ``inp``, ``su2``, ``foam``, ...
    timeout : float, optional
        Seconds a case may run before it is cancelled (default: no limit).
    workers : int, optional
        Processes of the local cluster started for the batch (default: one per core).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to use instead.
    client : distributed.Client, optional
        A client to use as it is (neither ``workers`` nor ``scheduler`` then).
    progress : callable, optional
        Told a :class:`BatchProgress` as each case finishes.

    Raises
    ------
    MissingDependencyError
        Without the ``batch`` extra, before any work.
    InputError
        Bad cases or options (:func:`collect_cases`, :func:`check_formats`), before any work.
    """
    require_dask()
    found = collect_cases(cases, method=method, size=size)
    formats = check_formats(formats)
    if timeout is not None and not (isinstance(timeout, int | float) and timeout > 0):
        raise OptionError(f"timeout must be a positive number of seconds, not {timeout!r}")
    check_outdir(outdir, found, formats)
    options: dict[str, Any] = {
        "outdir": outdir,
        "formats": formats,
        "timeout": timeout,
        "progress": progress,
    }
    if client is not None and (workers is not None or scheduler is not None):
        raise OptionError("client is a cluster of its own: not with workers or scheduler")
    if client is not None:
        return results_frame(run_cases(found, client=client, **options))
    with open_client(workers=workers, scheduler=scheduler) as own:
        return results_frame(run_cases(found, client=own, **options))


def check_outdir(outdir: str | os.PathLike, cases: Sequence[Case], formats: Sequence[str]) -> None:
    """Refuse, before any work, an output folder that cannot be written or outputs that would
    overwrite an input.

    Raises
    ------
    OutputError
    """
    from quadblock.writers.registry import files_of, folders_of
    from quadblock.writers.transaction import check_targets

    outdir = Path(outdir)
    files = [outdir / RESULTS_CSV, outdir / RESULTS_PARQUET]
    folders = []
    for case in cases:
        # With a format's companion files and the folders it replaces whole (a .vtm's pieces),
        # as `quadblock mesh` checks them: a .vtm folder cannot also be a case folder.
        for path in output_paths(outdir, case.name, formats):
            files += files_of(path)
            folders += folders_of(path)
        files.append(report_path(outdir, case.name))
    check_targets(files, folders, inputs=[c.file for c in cases])
