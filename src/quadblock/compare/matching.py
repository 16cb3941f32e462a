"""Matching a Gmsh peer's element count to the MA mesh's by its ``Mesh.MeshSizeMax``.

Secant steps on ``log count`` against ``log size``, bisection once the target is bracketed,
and samples around the trend where the counts scatter (:func:`next_size`); at most
``max_tries`` meshes, the best kept (:func:`match_count`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np

from quadblock.compare.records import (
    COUNT_TOLERANCE,
    GMSH_TIMEOUT,
    MAX_TRIES,
    MethodResult,
    PeerMesh,
)
from quadblock.compare.runner import GmshError, run_gmsh
from quadblock.geometry.domain import Domain
from quadblock.quality import quad_quality

#: First Mesh.MeshSizeMax tried, as a multiple of h. The quasi-structured mesher makes quads
#: about half the size it is given (about four times as many as Frontal-Delaunay + Blossom).
FIRST_SIZE = {"gmsh-paving": 1.0, "gmsh-quasi-structured": 2.0}
#: Relative difference under which two sizes are the same (the count-matching search stops).
SIZE_RESOLUTION = 5e-3


def match_count(
    domain: Domain,
    method: str,
    h: float,
    target: int | None,
    *,
    tolerance: float = COUNT_TOLERANCE,
    max_tries: int = MAX_TRIES,
    timeout: float = GMSH_TIMEOUT,
    run: Callable[..., PeerMesh] = run_gmsh,
) -> MethodResult:
    """A Gmsh row, its size adjusted until its element count is within ``tolerance``.

    Parameters
    ----------
    domain : Domain
    method : str
        One of :data:`~quadblock.compare.records.PEERS`.
    h : float
        Our target element size; the first try is at :data:`FIRST_SIZE` times it.
    target : int or None
        The MA mesh's element count; None meshes once.
    tolerance : float
        Relative count difference that ends the search.
    max_tries : int
        Most meshes made.
    timeout : float
        Seconds one mesh may take.
    run : callable, optional
        ``run(domain, method, size, timeout) -> PeerMesh`` (default :func:`run_gmsh`).
    """
    size: float | None = FIRST_SIZE[method] * h
    tries: list[PeerMesh] = []
    failure: str | None = None
    try:
        while size is not None:
            tries.append(run(domain, method, size, timeout))
            if target is None or len(tries) >= max_tries:
                break
            if abs(tries[-1].elements - target) <= tolerance * target:
                break
            size = next_size(tries, target)
    except GmshError as exc:
        if not tries:
            return MethodResult(method, f"failed: {exc}")
        failure = f"try {len(tries) + 1} failed ({exc}); the best earlier try is kept"
    if target is None:
        best = tries[-1]
    else:
        best = min(tries, key=lambda t: abs(t.elements - target))
    notes = _match_notes(tries, best, target, tolerance=tolerance, failure=failure)
    return MethodResult(
        method,
        "ok",
        points=best.points,
        quads=best.quads,
        triangles=best.triangles,
        quality=quad_quality(best.points, best.quads),
        seconds=best.seconds,
        seconds_total=float(sum(t.seconds for t in tries)),
        size=best.size,
        tries=len(tries),
        notes=tuple(notes),
    )


def _match_notes(
    tries: Sequence[PeerMesh],
    best: PeerMesh,
    target: int | None,
    *,
    tolerance: float,
    failure: str | None,
) -> list[str]:
    """The notes of :func:`match_count`'s row: the size kept, how far its count is off the
    ``target`` and what was tried round it, triangles left, a try that failed."""
    notes = [f"Mesh.MeshSizeMax = {best.size:.4g} (try {tries.index(best) + 1} of {len(tries)})"]
    if target is None:
        notes.append("no MA mesh to match: meshed once at Mesh.MeshSizeMax = h")
    else:
        off = (best.elements - target) / target
        if abs(off) > tolerance:
            notes.append(f"count {100 * off:+.1f}% off after {len(tries)} tries")
            bracket = _bracket(tries, target)
            if bracket:
                notes.append(bracket)
    if len(best.triangles):
        notes.append(f"{len(best.triangles)} triangles left: measures are of the quads only")
    if failure:
        notes.append(failure)
    return notes


def _scattered(tries: Sequence[PeerMesh]) -> bool:
    """True when a larger size gave clearly more elements: the count does not follow the size
    (Gmsh's quasi-structured mesher), so a bracket says little."""
    ordered = sorted(tries, key=lambda t: t.size)
    return any(b.elements > 1.05 * a.elements for a, b in itertools.pairwise(ordered))


def _explore(tries: Sequence[PeerMesh], target: int) -> float:
    """A size near the trend ``count = c / size**2`` through every try, spread over
    [0.8, 1.25] times it by a golden-ratio sequence: a search where the count scatters."""
    c = float(np.median([t.elements * t.size**2 for t in tries if t.elements > 0]))
    spread = math.log(1.25)
    phase = (len(tries) * 0.6180339887498949) % 1.0
    return math.sqrt(c / target) * math.exp(spread * (2.0 * phase - 1.0))


def _bracket(tries: Sequence[PeerMesh], target: int) -> str:
    """The two nearest sizes tried on either side of the target's count, in words ("" if the
    tries are all on one side)."""
    fine = [t for t in tries if t.elements > target]
    coarse = [t for t in tries if t.elements < target]
    if not fine or not coarse:
        return ""
    lo = max(fine, key=lambda t: t.size)
    hi = min(coarse, key=lambda t: t.size)
    return (
        f"Mesh.MeshSizeMax {lo.size:.5g} gave {lo.elements} elements, "
        f"{hi.size:.5g} gave {hi.elements}"
    )


def next_size(tries: Sequence[PeerMesh], target: int) -> float | None:
    """The next ``Mesh.MeshSizeMax`` to try, or None when no size can do better.

    A secant step on log count against log size through the two tries nearest the target
    (the count falls about as ``size ** -2``: that slope is used while there is one try, or
    when two tries do not give a falling slope); once the target is bracketed by a size that
    gives too many elements and a larger one that gives too few, a step out of the bracket is
    replaced by a geometric bisection. Gmsh's counts jump where a curve gains a segment (and
    the quasi-structured mesher's scatter around the trend), so the bisection also serves as a
    search. None when the bracket has shrunk to nothing: the count jumps over the target.
    """
    usable = [t for t in tries if t.elements > 0]
    if not usable:
        return tries[-1].size * 2.0
    # Nearest count first; among equal counts the size nearest the target's side (the
    # largest of those with too many elements, the smallest of those with too few).
    ranked = sorted(
        usable,
        key=lambda t: (
            abs(math.log(t.elements / target)),
            -t.size if t.elements > target else t.size,
        ),
    )
    best = ranked[0]
    slope = -2.0
    other = next((t for t in ranked[1:] if t.size != best.size), None)
    if other is not None and other.elements != best.elements:
        measured = math.log(best.elements / other.elements) / math.log(best.size / other.size)
        if -8.0 < measured < -0.25:
            slope = measured
    guess = best.size * (target / best.elements) ** (1.0 / slope)
    too_fine = [t.size for t in tries if t.elements > target]
    too_coarse = [t.size for t in tries if t.elements < target]
    if too_fine and too_coarse:
        lo, hi = max(too_fine), min(too_coarse)
        if lo < hi:
            if hi / lo < 1.0 + SIZE_RESOLUTION:
                return _explore(tries, target) if _scattered(tries) else None
            if not lo < guess < hi:
                guess = math.sqrt(lo * hi)
    while any(abs(guess / t.size - 1.0) < 0.1 * SIZE_RESOLUTION for t in tries):
        # The step repeats a size (a flat count): move by the resolution, the right way.
        guess *= (1.0 + SIZE_RESOLUTION) ** (1 if best.elements > target else -1)
    return guess
