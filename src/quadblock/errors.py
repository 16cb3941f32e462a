"""The exceptions quadblock raises: one base class, a few precise kinds.

The command-line interface maps :class:`InputError` (and its subclasses) to exit status 2 and
every other :class:`QuadblockError` to exit status 1. Messages are one line and say where the
problem is: ``loop 2 crosses itself near (3.1, 0.4)``.
"""

from __future__ import annotations

from contextvars import ContextVar

#: Where the points of messages are: the shift from the frame a computation runs in to the
#: user's coordinates (:class:`quadblock.frame.Frame`), (0, 0) outside one.
MESSAGE_SHIFT: ContextVar[tuple[float, float]] = ContextVar("message_shift", default=(0.0, 0.0))


class QuadblockError(Exception):
    """Base class of every error quadblock raises on purpose."""


class InputError(QuadblockError):
    """The input (a file, a domain, an option) is wrong; the user can fix it."""


class ReadError(InputError):
    """A file is missing, empty, truncated, or not of the format its extension says."""


class UnsupportedEntityError(InputError):
    """A file holds an entity that cannot be turned into a boundary curve."""


class InvalidGeometryError(InputError):
    """The curves do not bound a valid region: crossings, open chains, zero area, NaN, ..."""


class OptionError(InputError, ValueError):
    """An option has a value outside its valid choices."""


class MissingDependencyError(InputError, ImportError):
    """An optional dependency is not installed; the message names the extra to install.

    An input error: the user fixes it by installing the extra (or asking for another output).
    """


class InternalError(QuadblockError):
    """An invariant the code guarantees did not hold: a bug, never a user's fault."""


def format_point(point) -> str:
    """``(x, y)`` with four significant digits, the way every message names a place.

    Inside a :class:`quadblock.frame.Frame` the point is named in the user's coordinates.
    """
    dx, dy = MESSAGE_SHIFT.get()
    x, y = (float(v) for v in point[:2])
    return f"({x + dx:.4g}, {y + dy:.4g})"


class AttemptError(QuadblockError):
    """One attempt of a method did not work: a face with five corners, a chord that does not
    close, a block that folded. It is caught and the next attempt (and at last the fallback
    decomposition) is tried; it reaches a user only through a bug, as :class:`InternalError`.
    """


class MeshCheckError(AttemptError):
    """A mesh failed :func:`~quadblock.meshing.validate.validate_mesh`: the layout it came from
    gives way to the next one. Nothing that fails this check is ever written.
    """


class OutputError(InputError, OSError):
    """An output cannot be written (permissions, a directory in the way, a full disk, ...).

    The message names the user's path, never a temporary file. It is an :class:`OSError` too,
    so that code catching the operating system's error still catches it.
    """


class QuadblockWarning(UserWarning):
    """Something in the input was left out or taken on trust; the result is still valid.

    Issued with :func:`warnings.warn`; the command line prints each as one ``warning:`` line
    and lists them in the JSON report.
    """
