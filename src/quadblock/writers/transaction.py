"""Outputs that appear all together or not at all, for a whole run.

A run writes several files: each ``-o`` mesh, the report, the pictures. Each is written to a
temporary file (or folder) in its target's folder, so that the final rename stays on one file
system and is atomic. When its writer returns, the file is flushed to disk (fsync) and checked:
not empty, and whatever check its format has (a PNG ends with its ``IEND`` chunk; a writer may
add a read-back of its own). Only when every output of the run is ready are they renamed into
place; a failure before that (an error, Ctrl-C, SIGTERM) removes every temporary file and every
folder made for them, and leaves the targets as they were.

An existing target keeps its permission bits; a new one gets those a plain ``open()`` would
give (``0o666`` less the umask), not ``mkstemp``'s private ``0o600``.

Inside :func:`transaction`, :func:`quadblock.writers.atomic_path` stages files in it; outside
any, each :func:`~quadblock.writers.atomic_path` is a transaction of one file.
"""

from __future__ import annotations

import contextvars
import errno
import os
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from quadblock.errors import InternalError, OutputError

_current: contextvars.ContextVar[Transaction | None] = contextvars.ContextVar(
    "quadblock_output_transaction", default=None
)


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwinds like Ctrl-C, so that every temporary file is removed."""


def output_error(target: str | os.PathLike, exc: BaseException) -> OutputError:
    """An :class:`OutputError` naming ``target`` for the operating system's error ``exc``."""
    if isinstance(exc, OutputError):
        return exc
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    code = exc.errno if isinstance(exc, OSError) else None
    error = OutputError(f"{target}: cannot write it: {reason or type(exc).__name__}")
    error.errno = code
    return error


@dataclass
class _Staged:
    target: Path
    temporary: Path
    directory: bool
    ready: bool = False


def _umask() -> int:
    """The process's umask, read without setting it where Linux tells it (other threads may
    be making files meanwhile); elsewhere set and set back."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _new_mode(directory: bool) -> int:
    return (0o777 if directory else 0o666) & ~_umask()


def _fsync_path(path: Path) -> None:
    """Sync a file we wrote, or a folder we wrote with everything in it, to disk."""
    if path.is_dir():
        for child in path.rglob("*"):
            if child.is_file():
                _fsync_path(child)
    _fsync_entry(path)


def _fsync_entry(path: Path) -> None:
    """Sync one file, or one folder's own entries (its list of names), not what is in it.

    The folder an output goes into holds the user's other files: only its entries need
    syncing for the rename to survive a crash (syncing all it holds took 52 s in /tmp).
    """
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if path.is_dir() else 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    except OSError as exc:
        # Some file systems cannot fsync a folder; the files in it are synced already.
        if not path.is_dir() or exc.errno not in (errno.EINVAL, errno.EBADF):
            raise
    finally:
        os.close(fd)


def _check_png(path: Path) -> None:
    with open(path, "rb") as f:
        head = f.read(8)
        f.seek(max(os.path.getsize(path) - 12, 0))
        tail = f.read()
    if head != b"\x89PNG\r\n\x1a\n" or b"IEND" not in tail:
        raise OSError(errno.EIO, "the PNG file came out incomplete")


#: Checks of a finished temporary file, by the target's suffix.
#: Outputs that are empty by design: an OpenFOAM case's ``.foam`` file only names the case.
EMPTY_OUTPUTS = frozenset({".foam"})
SUFFIX_CHECKS: dict[str, Callable[[Path], None]] = {".png": _check_png}


class Transaction:
    """The outputs of one run: staged, verified, then renamed into place together."""

    def __init__(self) -> None:
        self._staged: list[_Staged] = []
        self._made_folders: list[Path] = []

    @property
    def targets(self) -> list[Path]:
        """The paths staged so far, in order."""
        return [s.target for s in self._staged]

    def stage(self, target: str | os.PathLike, *, directory: bool = False) -> Path:
        """A new temporary file (or folder) next to ``target``, to be renamed onto it.

        Raises
        ------
        OutputError
            When ``target`` is staged twice, a folder or file is in its way, or its folder
            cannot be made or written.
        """
        target = Path(target)
        if target in self.targets:
            raise OutputError(f"{target}: written twice in one run")
        if not directory and target.is_dir():
            raise OutputError(f"{target}: is a directory")
        if directory and target.exists() and not target.is_dir():
            raise OutputError(f"{target}: a file is in the way of this folder")
        try:
            self._make_folder(target.parent)
            prefix = f".{target.name}."
            if directory:
                tmp = tempfile.mkdtemp(prefix=prefix, dir=target.parent)
            else:
                fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=target.suffix, dir=target.parent)
                os.close(fd)
        except OSError as exc:
            raise output_error(target, exc) from exc
        self._staged.append(_Staged(target, Path(tmp), directory))
        return Path(tmp)

    def _make_folder(self, folder: Path) -> None:
        missing = []
        while not folder.exists():
            missing.append(folder)
            if folder.parent == folder:
                break
            folder = folder.parent
        if folder.exists() and not folder.is_dir():
            raise OSError(errno.ENOTDIR, f"{folder} is a file, not a folder")
        for path in reversed(missing):
            path.mkdir()
            self._made_folders.append(path)

    def _entry(self, temporary: Path) -> _Staged:
        for entry in self._staged:
            if entry.temporary == Path(temporary):
                return entry
        raise InternalError(f"{temporary} is not a file of this output transaction")

    def finish(self, temporary: str | os.PathLike, check: Callable[[Path], None] | None = None):
        """The writer of ``temporary`` is done: sync it to disk and check it.

        Raises
        ------
        OutputError
            Naming the target, when the file is empty or a check fails.
        """
        entry = self._entry(Path(temporary))
        checks = [SUFFIX_CHECKS.get(entry.target.suffix.lower()), check]
        try:
            _fsync_path(entry.temporary)
            empty_ok = entry.target.suffix.lower() in EMPTY_OUTPUTS
            if not entry.directory and not empty_ok and entry.temporary.stat().st_size == 0:
                raise OSError(errno.EIO, "the writer wrote nothing")
            for run_check in filter(None, checks):
                run_check(entry.temporary)
        except OSError as exc:
            raise output_error(entry.target, exc) from exc
        entry.ready = True

    def discard(self, temporary: str | os.PathLike) -> None:
        """Remove ``temporary``: its writer failed."""
        entry = self._entry(Path(temporary))
        _remove(entry.temporary)
        self._staged.remove(entry)

    def commit(self) -> None:
        """Rename every staged file onto its target, or put every target back as it was.

        An old file is kept as a hard link until every rename is done (moved aside where the
        file system has no hard links), an old folder is moved aside; if a rename fails, the
        targets done so far get their old contents back and new ones are removed.

        Raises
        ------
        InternalError
            When a staged file was never finished.
        OutputError
            When a rename fails.
        """
        unfinished = [str(s.target) for s in self._staged if not s.ready]
        if unfinished:
            raise InternalError(f"outputs never finished: {', '.join(unfinished)}")
        done: list[tuple[_Staged, Path | None]] = []
        for entry in self._staged:
            try:
                done.append((entry, _install(entry)))
            except OSError as exc:
                _roll_back(done)
                raise output_error(entry.target, exc) from exc
        for _, old in done:
            if old is not None:
                _remove(old.parent)
        for folder in {entry.target.parent for entry in self._staged}:
            _fsync_entry(folder)  # the renames themselves survive a crash
        self._staged.clear()
        self._made_folders.clear()

    def abort(self) -> None:
        """Remove every temporary file and every folder made for them."""
        for entry in self._staged:
            _remove(entry.temporary)
        self._staged.clear()
        for folder in reversed(self._made_folders):
            try:
                folder.rmdir()
            except OSError:
                pass  # not empty: something else put a file there since
        self._made_folders.clear()


def _install(entry: _Staged) -> Path | None:
    """Rename ``entry``'s temporary onto its target; return where the old target is kept."""
    target = entry.target
    exists = target.exists()
    os.chmod(
        entry.temporary,
        stat.S_IMODE(target.stat().st_mode) if exists else _new_mode(entry.directory),
    )
    old = None
    if exists:
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent)) / target.name
        # A file stays in place until the rename replaces it; a folder cannot be replaced
        # whole, and some file systems have no hard links: those are moved aside.
        if entry.directory or not _hard_link(target, old):
            os.replace(target, old)
    os.replace(entry.temporary, target)
    return old


def _hard_link(path: Path, link: Path) -> bool:
    try:
        os.link(path, link)
    except OSError:
        return False
    return True


def _roll_back(done: list[tuple[_Staged, Path | None]]) -> None:
    """Put back the targets of the renames ``done``: old contents back, new targets gone."""
    for entry, old in reversed(done):
        try:
            if old is None or entry.directory:
                _remove(entry.target)  # new, or a folder to swap back
            if old is not None:
                os.replace(old, entry.target)
                _remove(old.parent)
        except OSError:
            pass  # put back what can be; the error that stopped the commit is raised


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def current() -> Transaction | None:
    """The transaction of the enclosing :func:`transaction` block, if any."""
    return _current.get()


@contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` (in the main thread only, where signals arrive)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(f"terminated by signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def transaction(*, handle_sigterm: bool = False) -> Iterator[Transaction]:
    """Stage every output written in the block; rename them all into place when it ends.

    Parameters
    ----------
    handle_sigterm : bool
        Turn SIGTERM into :class:`Terminated` while the block runs, so that a killed run
        removes its temporary files (for the command line; a library leaves signals alone).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from quadblock.writers import atomic_path
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with transaction():
    ...     with atomic_path(folder / "a.txt") as tmp:
    ...         _ = tmp.write_text("a")
    ...     (folder / "a.txt").exists()
    False
    >>> (folder / "a.txt").read_text()
    'a'
    """
    if _current.get() is not None:
        raise InternalError("output transactions do not nest")
    active = Transaction()
    token = _current.set(active)
    guard = _terminate_as_interrupt() if handle_sigterm else _nothing()
    hold = _signals_held if handle_sigterm else _nothing
    try:
        with guard:
            try:
                yield active
                with hold():
                    active.commit()
            except BaseException:
                with hold():
                    active.abort()
                raise
    finally:
        _current.reset(token)


@contextmanager
def _nothing() -> Iterator[None]:
    yield


@contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the renames (or the clean-up) run, not half of them.

    A signal that arrives meanwhile is noted, and raised again when the block ends. (Masking
    the signals would not do: another thread that does not mask them would take them.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, frame: arrived.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for signum in dict.fromkeys(arrived):
            signal.raise_signal(signum)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` in full through ``os.write``, or raise :class:`OSError`.

    ``os.write`` may write less than it was given (a full disk, a signal); every byte is
    accounted for, and a write that makes no progress is a full disk.
    """
    view = memoryview(data)
    # A new file gets the mode open() gives (the umask applies); a staged one is set on commit.
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
    try:
        while view:
            written = os.write(fd, view[: 1 << 24])
            if written <= 0:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            view = view[written:]
    finally:
        os.close(fd)


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """:func:`write_bytes` of ``text`` encoded."""
    write_bytes(path, text.encode(encoding))


def _identity(path: Path) -> tuple:
    """What tells two paths apart: the file itself when it exists (hard links, symlinks)."""
    try:
        st = os.stat(path)
    except OSError:
        return ("path", os.path.realpath(path))
    return ("inode", st.st_dev, st.st_ino)


def _probe_folder(target: Path) -> None:
    """Raise :class:`OSError` unless files can be made where ``target`` goes."""
    folder = target.parent
    while not folder.exists() and folder.parent != folder:
        folder = folder.parent
    if not folder.is_dir():
        raise OSError(errno.ENOTDIR, f"{folder} is a file, not a folder")
    # os.access says yes to root on a read-only mount: making a file is the only true test.
    probe = tempfile.mkdtemp(prefix=".quadblock-probe.", dir=folder)
    os.rmdir(probe)


def check_targets(
    files: Sequence[str | os.PathLike],
    folders: Sequence[str | os.PathLike] = (),
    inputs: Sequence[str | os.PathLike] = (),
) -> None:
    """Refuse, before any work, outputs that cannot be written or would destroy an input.

    Parameters
    ----------
    files, folders : sequences of paths
        The files, and the folders replaced whole (a ``.vtm``'s pieces), a run will write.
    inputs : sequence of paths
        The files the run reads.

    Raises
    ------
    OutputError
        Naming the first output that is an input, is given twice, lies in a folder that
        another output replaces whole (so would an input), has a folder (or a file) in its way,
        or whose folder cannot be made or written.
    """
    replaced = [os.path.realpath(p) + os.sep for p in folders]
    for path in [*files, *inputs]:
        inside = [f for f in replaced if os.path.realpath(path).startswith(f)]
        if inside:
            raise OutputError(f"{path}: is in {inside[0][:-1]}, which an output replaces whole")
    taken = {_identity(Path(p)): "input" for p in inputs}
    for target, is_folder in [(Path(p), False) for p in files] + [(Path(p), True) for p in folders]:
        key = _identity(target)
        if taken.get(key) == "input":
            raise OutputError(f"{target}: is an input of this run; it would be overwritten")
        if key in taken:
            raise OutputError(f"{target}: is written twice in one run")
        taken[key] = "output"
        if not is_folder and target.is_dir():
            raise OutputError(f"{target}: is a directory")
        if is_folder and target.exists() and not target.is_dir():
            raise OutputError(f"{target}: a file is in the way of this folder")
        try:
            _probe_folder(target)
        except OSError as exc:
            raise output_error(target, exc) from exc
