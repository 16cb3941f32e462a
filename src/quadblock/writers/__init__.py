"""Writers: files written through a temporary file and renamed, never half written.

Every writer writes through :func:`atomic_path`; inside a
:func:`~quadblock.writers.transaction.transaction` the renames wait for the whole run's
outputs (see :mod:`quadblock.writers.transaction`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadblock.patches import PatchType, patch_types_of
from quadblock.writers.transaction import current, output_error, transaction


@contextmanager
def atomic_path(
    path: str | os.PathLike,
    *,
    directory: bool = False,
    check: Callable[[Path], None] | None = None,
) -> Iterator[Path]:
    """Yield a temporary path next to ``path``, renamed onto it once the output is whole.

    Parameters
    ----------
    path : str or PathLike
    directory : bool
        Stage a folder instead of a file (it replaces the folder ``path`` whole).
    check : callable, optional
        Called with the temporary path once written (a read-back); raises :class:`OSError`.

    Raises
    ------
    OutputError
        For any :class:`OSError` while writing, naming ``path`` (not the temporary file).
    """
    active = current()
    if active is None:
        with transaction(), atomic_path(path, directory=directory, check=check) as tmp:
            yield tmp
        return
    tmp = active.stage(path, directory=directory)
    try:
        yield tmp
        active.finish(tmp, check)
    except OSError as exc:
        active.discard(tmp)
        raise output_error(path, exc) from exc
    except BaseException:
        active.discard(tmp)
        raise


def table(row: str, values) -> str:
    """``row`` (a ``%`` format of one line) filled from the rows of ``values``, all at once.

    Formatting the whole table in one pass is about 3 times faster than a line at a time,
    which matters at 10^6 elements. ``%d`` formats a float that holds an integer exactly, so
    that node numbers and coordinates can share one float64 array (exact below 2^53).

    Examples
    --------
    >>> table("%d %r\\n", [[1, 0.5], [2, 0.25]])
    '1 0.5\\n2 0.25\\n'
    """
    values = np.asarray(values)
    return (row * len(values)) % tuple(values.ravel().tolist())


def distinct_names(
    names: Iterable[str],
    *,
    taken: Iterable[str] = (),
    fold: Callable[[str], str] = str,
    limit: int | None = None,
) -> list[str]:
    """``names`` in order, each one met before (or taken) suffixed ``_2``, ``_3``, ... to be new.

    Parameters
    ----------
    names : iterable of str
    taken : iterable of str
        Names the file uses itself.
    fold : callable
        Names equal after ``fold`` clash (``str.upper`` where the format ignores case).
    limit : int, optional
        Longest name: a suffixed name is cut to make room for its suffix.

    Examples
    --------
    >>> distinct_names(["wall", "wall", "inlet", "wall"])
    ['wall', 'wall_2', 'inlet', 'wall_3']
    >>> distinct_names(["nall", "Wall", "wall"], taken=["NALL"], fold=str.upper)
    ['nall_2', 'Wall', 'wall_2']
    """
    seen = {fold(name) for name in taken}
    out: list[str] = []
    for name in names:
        candidate, k = name, 1
        while fold(candidate) in seen:
            k += 1
            suffix = f"_{k}"
            stem = name if limit is None else name[: limit - len(suffix)]
            candidate = stem + suffix
        seen.add(fold(candidate))
        out.append(candidate)
    return out


@dataclass(frozen=True)
class TypeGroup:
    """The patches of one type, as one more named set in a file (msh physical group, Abaqus
    set): ``name`` is the type's, made distinct from the patch names the file writes."""

    name: str
    type: PatchType
    patches: tuple[int, ...]


def type_groups(
    mesh, written_names: Sequence[str], *, fold: Callable[[str], str] = str
) -> tuple[TypeGroup, ...]:
    """One group per patch type the mesh uses, plain patches aside (they are no kind of
    boundary condition); none where one patch of that very name is the whole group already.

    ``written_names`` are the patch names as the file writes them; ``fold`` makes names that
    the format takes as equal clash (``str.upper`` for Abaqus).
    """
    kinds = patch_types_of(mesh)
    groups = []
    for kind in PatchType:
        members = tuple(k for k, t in enumerate(kinds) if t is kind)
        if kind is PatchType.PATCH or not members:
            continue
        if len(members) == 1 and fold(written_names[members[0]]) == fold(str(kind)):
            continue
        groups.append((kind, members))
    taken = [*written_names]
    names = distinct_names([str(kind) for kind, _ in groups], taken=taken, fold=fold)
    return tuple(
        TypeGroup(name, kind, members) for name, (kind, members) in zip(names, groups, strict=True)
    )
