"""One Gmsh session helper, for the CAD reader and the Gmsh peers of ``quadblock compare``.

gmsh is an optional dependency (the ``[cad]`` and ``[peers]`` extras): :func:`import_gmsh`
imports it or says what to install, and :func:`gmsh_model` gives a fresh model with some
options set, leaving a caller's own session (a notebook, a peer mesher) as it found it.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from types import ModuleType

from quadblock.errors import MissingDependencyError


def import_gmsh(purpose: str, hint: str) -> ModuleType:
    """The gmsh module, or :class:`~quadblock.errors.MissingDependencyError`.

    Parameters
    ----------
    purpose : str
        What needs gmsh, for the message (``"reading STEP/IGES"``).
    hint : str
        What to install (``"pip install 'quadblock[cad]'"``).
    """
    try:
        import gmsh
    except ImportError as exc:
        raise MissingDependencyError(f"{purpose} needs gmsh: {hint}") from exc
    return gmsh


@contextmanager
def gmsh_model(gmsh, options: Mapping[str, float | str], *, prefix: str) -> Iterator[str]:
    """A fresh gmsh model with ``options`` set, removed afterwards; yields its name.

    When the caller already runs gmsh, its session is kept: only the model added here is
    removed, and the previous model and option values come back. Otherwise the session is
    this model's own and is finalised after it. ``interruptible=False`` because gmsh would
    otherwise replace Python's SIGINT handler (and, in gmsh 4.15, not put it back), and
    ``readConfigFiles=False`` so that a user's gmshrc cannot change what is read or meshed.

    Parameters
    ----------
    gmsh : module
    options : mapping of str to float or str
        Numbers through ``gmsh.option.setNumber``, strings through ``setString``.
    prefix : str
        Start of the model's name (the rest is unique).
    """
    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        previous = None
    else:
        previous = gmsh.model.getCurrent()
    saved = {}
    for key, value in options.items():
        get, set_ = (
            (gmsh.option.getString, gmsh.option.setString)
            if isinstance(value, str)
            else (gmsh.option.getNumber, gmsh.option.setNumber)
        )
        saved[key] = (set_, get(key))
        set_(key, value)
    name = f"{prefix}-{uuid.uuid4().hex}"
    gmsh.model.add(name)
    try:
        yield name
    finally:
        if owner:
            gmsh.finalize()
        else:
            gmsh.model.setCurrent(name)
            gmsh.model.remove()
            if previous is not None:
                gmsh.model.setCurrent(previous)
            for key, (set_, value) in saved.items():
                set_(key, value)
