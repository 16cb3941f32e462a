"""Trimming, splitting and classifying the loops of one offset step (paper §6, Fig. 14).

After the pair-wise offset (:func:`~quadblock.offset.curves.raw_offset`) the loops of a region
may cross themselves and each other. They are split at every intersection and each piece of
the plane they bound gets its winding number ``w`` with respect to all of them:

* ``w >= 1``: the **valid** region (each piece of boundary keeps the orientation of the curve it
  was offset from: outer loops counter-clockwise, inner loops clockwise, §6);
* ``w <= -1``: **invalid** loops, bounded by pieces whose orientation is reversed. An invalid
  region that touches the valid region at one place is a *local* invalid loop; one that touches
  it at two places is a *global invalid loop* (GIL), and each GIL raises chi by one (the
  theorem of §6). In general removing an invalid region of Euler characteristic ``chi_I`` glued
  to the valid region at ``m`` places raises chi by ``m - chi_I`` (Mayer-Vietoris): ``m - 1``
  for the paper's simple faces, and 1 for a ring of invalid pieces round a hole that vanishes
  with them in one (coarse) step.

Winding numbers are robust where orientation alone is not: a swallowtail of an inner loop is
clockwise, like a valid inner loop, but its winding number is -1. The theorem also takes the
valid and invalid loops together to have as many holes as the region before; pieces of
``w = 0`` that are no hole of it (a hole's corner cut off by another hole's offset, a knot of
tiny edges) are counted with the invalid loop round them (:func:`_pockets`).

The intersections are found on a fine sampling of the exact curves by GEOS (shapely), with
snap rounding on a grid of 1e-9 of the domain's diagonal, so that coincident pieces (collinear
edges that overlap once offset) are merged. Each piece of a valid loop is then mapped back to
the exact offset curve it lies on, and its ends to the exact intersection of the exact curves:
the corners and their correspondences come from the curves, not from the sampling. Where the
sampling and the exact curves disagree (a tiny arc run whose exact ends come out in the wrong
order, :func:`_fix_reversed`; a valid piece thinner than the sampling deviation), the exact
curves decide.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from quadblock.errors import AttemptError, format_point
from quadblock.geometry.domain import Domain
from quadblock.offset.curves import (
    ARC,
    LINE,
    OffsetLoop,
    RawLoop,
    RowArrays,
    cross2,
    intersect_supports,
    rot90,
)
from quadblock.tolerance import (
    OFFSET_CONTACT_RELATIVE as CONTACT_RELATIVE,
)
from quadblock.tolerance import OFFSET_GRID_RELATIVE as GRID_RELATIVE
from quadblock.tolerance import OFFSET_SLIVER_RELATIVE as SLIVER_RELATIVE

#: Arcs are sampled for the arrangement within this fraction of the domain's sampling tolerance.
SAMPLE_FRACTION = 0.5


@dataclass(frozen=True)
class OffsetTolerance:
    """Lengths that decide equality while offsetting, from the domain's diagonal.

    Attributes
    ----------
    grid : float
        Snap-rounding grid of the arrangement.
    contact : float
        Touching distance (a corner on an invalid loop, a join on a valid vertex).
    merge : float
        Pieces shorter than this are points; arcs with a smaller radius have vanished.
    sliver : float
        Valid pieces thinner than this are dropped.
    sample : float
        Chord deviation of arcs in the arrangement; valid pieces thinner than this are
        invalid (below what the arrangement resolves).
    """

    grid: float
    contact: float
    merge: float
    sliver: float
    sample: float

    @classmethod
    def of(cls, domain: Domain) -> OffsetTolerance:
        tol = domain.tolerance
        diag = tol.diagonal
        return cls(
            grid=GRID_RELATIVE * diag,
            contact=CONTACT_RELATIVE * diag,
            merge=tol.merge,
            sliver=SLIVER_RELATIVE * diag,
            sample=SAMPLE_FRACTION * tol.sample,
        )


@dataclass(frozen=True, eq=False)
class InvalidLoop:
    """An invalid region of one offset step: a local invalid loop or a GIL (§6, Fig. 14).

    Attributes
    ----------
    step : int
        The offset step it was found in.
    rings : tuple of (k, 2) float
        Its outline, exterior first (closed polylines, first point repeated).
    contacts : (m, 2) float
        One point per place where it touches the valid region.
    chi : int
        Its own Euler characteristic: 1 for a simple face (the paper's case), 0 for a ring of
        invalid pieces round a hole that vanished with them.
    """

    step: int
    rings: tuple[np.ndarray, ...]
    contacts: np.ndarray
    chi: int = 1

    @property
    def is_global(self) -> bool:
        """True for a GIL: it touches the valid region at two places or more."""
        return len(self.contacts) >= 2

    @property
    def chi_change(self) -> int:
        """Its share of the change of chi: ``m - 1`` for a simple face with ``m`` contacts.

        Removing a region glued to the valid one at ``m`` places changes chi by ``m - chi``
        (Mayer-Vietoris): 1 for a GIL (§6), 0 for a local invalid loop. An invalid piece found
        touching nothing (joined to the rest only through a sliver) counts as touching once:
        within one connected region a piece cannot vanish on its own.
        """
        return max(len(self.contacts), 1) - self.chi


@dataclass(frozen=True, eq=False)
class Resolution:
    """The valid loops of one region after one offset, and where their corners come from.

    Attributes
    ----------
    loops : tuple of OffsetLoop
        Valid loops; ``parent`` holds the row of the *region's* loops (numbered over its loops
        in order) each row was offset from.
    components : tuple of tuple of int
        Loops of each connected valid region, its outer loop first.
    vertex_raw : tuple of (m,) int
        Per loop and corner: the raw row (numbered over all raw loops of the region) whose
        start join this corner is, when the corner is that join (-1 otherwise: the corner is
        an intersection).
    vertex_invalid : tuple of (m,) int
        Per loop and corner: the invalid loop an intersection corner touches (-1 if none).
    invalid : tuple of InvalidLoop
    join_invalid : (r,) int
        Per raw row: the invalid loop its start join lies on (-1: none, or it is a corner).
    """

    loops: tuple[OffsetLoop, ...]
    components: tuple[tuple[int, ...], ...]
    vertex_raw: tuple[np.ndarray, ...]
    vertex_invalid: tuple[np.ndarray, ...]
    invalid: tuple[InvalidLoop, ...]
    join_invalid: np.ndarray

    @property
    def chi(self) -> int:
        """Euler characteristic of the valid region: components minus holes."""
        return sum(2 - len(c) for c in self.components)


@dataclass(frozen=True, eq=False)
class _Rows(RowArrays):
    """All raw rows of one region, concatenated."""

    source: np.ndarray
    origin: np.ndarray
    direction: np.ndarray
    next: np.ndarray
    rounded: np.ndarray


def _concat(raws: Sequence[RawLoop], sources: Sequence[OffsetLoop]) -> _Rows:
    base_src = np.cumsum([0] + [len(s) for s in sources])
    base_raw = np.cumsum([0] + [len(r) for r in raws])
    parts: dict[str, list[np.ndarray]] = {f.name: [] for f in fields(RowArrays)}
    source, origin, direction, nxt, rounded = [], [], [], [], []
    for i, (raw, src) in enumerate(zip(raws, sources, strict=True)):
        for k in parts:
            parts[k].append(getattr(raw, k))
        source.append(raw.source + base_src[i])
        origin.append(src.origin[raw.source])
        direction.append(raw.tangent)
        rounded.append(raw.is_rounded)
        m = len(raw)
        nxt.append(base_raw[i] + (np.arange(m) + 1) % max(m, 1))
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return _Rows(
        **cat,
        source=np.concatenate(source),
        origin=np.concatenate(origin),
        direction=np.concatenate(direction),
        next=np.concatenate(nxt),
        rounded=np.concatenate(rounded),
    )


def winding_numbers(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Winding numbers of closed chains of segments ``a -> b`` around ``points``.

    Parameters
    ----------
    points : (p, 2) float
    a, b : (s, 2) float
        Segment ends; together they form closed chains.

    Returns
    -------
    w : (p,) int
    """
    out = np.zeros(len(points), np.int64)
    chunk = max(1, 200_000 // max(len(a), 1))
    for lo in range(0, len(points), chunk):
        p = points[lo : lo + chunk]
        py, px = p[:, 1:2], p[:, 0:1]
        ay, by = a[None, :, 1], b[None, :, 1]
        cr = (b[None, :, 0] - a[None, :, 0]) * (py - ay) - (by - ay) * (px - a[None, :, 0])
        up = (ay <= py) & (by > py) & (cr > 0)
        down = (by <= py) & (ay > py) & (cr < 0)
        out[lo : lo + chunk] = up.sum(axis=1) - down.sum(axis=1)
    return out


def _support(rows: _Rows, q: int):
    if rows.kind[q] == LINE:
        return LINE, (rows.start[q], rows.direction[q])
    return ARC, (rows.center[q], abs(rows.rho[q]))


def _tangent(rows: _Rows, q: int, point: np.ndarray) -> np.ndarray:
    """Direction of travel of row ``q`` at ``point`` (on its support), not normalised."""
    if rows.kind[q] == LINE:
        return rows.direction[q]
    return np.sign(rows.sweep[q]) * rot90(point - rows.center[q])


def _refine(
    rows: _Rows, p: int, q: int, guess: np.ndarray, bound: float, turn: float = 0.0
) -> np.ndarray:
    """The exact intersection of rows ``p`` and ``q`` nearest to ``guess`` (else ``guess``).

    ``turn``: the sign of the sampled corner's turn from ``p`` to ``q`` (0: unknown). Two
    supports that cross twice cross the opposite ways round, so when the sampled corner
    turns clearly, the intersections where the exact curves turn the same way come first:
    the two crossings of a thin lens between nearly tangent curves (thinner than the
    sampling, whose corners both lie nearer one of them) go to the two corners they are.
    """
    ka, sa = _support(rows, p)
    kb, sb = _support(rows, q)
    pts = intersect_supports(ka, sa, kb, sb)
    if len(pts) == 0:
        return guess
    dist = np.hypot(*(pts - guess).T)
    if turn != 0.0 and len(pts) == 2:
        sense = np.array([cross2(_tangent(rows, p, c), _tangent(rows, q, c)) for c in pts])
        agree = (np.sign(sense) == np.sign(turn)) & (dist <= bound)
        if agree.sum() == 1:
            return pts[int(np.flatnonzero(agree)[0])]
    j = int(np.argmin(dist))
    return pts[j] if dist[j] <= bound else guess


def _loop_from_runs(rows: _Rows, run_rows, points, run_length, hole) -> OffsetLoop:
    """Rows of a valid loop: run ``r`` on raw row ``run_rows[r]`` from ``points[r]`` on."""
    q = np.asarray(run_rows)
    start = np.asarray(points, dtype=float)
    end = np.roll(start, -1, axis=0)
    kind = rows.kind[q]
    center = np.where((kind == ARC)[:, None], rows.center[q], np.nan)
    radius = np.where(kind == ARC, np.abs(rows.rho[q]), 0.0)
    sweep = np.zeros(q.size)
    arc = kind == ARC
    if arc.any():
        c = rows.center[q][arc]
        vs, ve = start[arc] - c, end[arc] - c
        a_s = np.arctan2(vs[:, 1], vs[:, 0])
        a_e = np.arctan2(ve[:, 1], ve[:, 0])
        direction = np.sign(rows.sweep[q][arc])
        turns = np.asarray(run_length)[arc] / np.maximum(radius[arc], 1e-300)
        turn = _arc_turn(direction * (a_e - a_s), turns)
        # A run left going backwards (:func:`_fix_reversed` leaves two runs) keeps its
        # direction: a hair of an arc, not the same arc turned round.
        sweep[arc] = direction * np.where(turn < 0.0, 1e-12, turn)
    direction = np.where((kind == LINE)[:, None], rows.direction[q], 0.0)
    return OffsetLoop(
        kind,
        start,
        end,
        center,
        radius,
        sweep,
        rows.origin[q],
        rows.source[q],
        hole,
        direction,
        rows.rounded[q],
    )


def _arc_turn(turn, sampled):
    """The turn of an arc run, ``turn`` (mod 2 pi) within half a turn of ``sampled``.

    ``turn`` is the angle from a run's exact start to its exact end in the arc's direction,
    known up to whole turns; ``sampled``, the turn of the run on the sampled arrangement,
    tells them apart: in ``[0, 2 pi)`` as a rule, a full turn more for a run that goes round
    (a circle from a point), a full turn less for a run whose exact end lies a little
    *behind* its exact start (ends refined onto the exact curves of a piece the sampling
    made a hair long), which turns by a little less than 0, not by almost a whole turn.
    :func:`_fix_reversed` mends such runs.
    """
    turn = np.asarray(turn, dtype=float) % (2.0 * math.pi)
    sampled = np.asarray(sampled, dtype=float)
    out = np.where(sampled > turn + math.pi, turn + 2.0 * math.pi, turn)
    # Short of a whole turn while the sampled run turns by much less: backwards.
    return np.where(sampled < turn - math.pi, turn - 2.0 * math.pi, out)


def _exact_turns(rows: _Rows, run_row, points, run_length) -> np.ndarray:
    """How far each run goes along its row, exactly: ``(r,)`` float, negative if backwards.

    Arcs: the turn from ``points[r]`` to ``points[r + 1]`` (:func:`_arc_turn`) times the
    radius; lines: the step along the row's direction.
    """
    q = np.asarray(run_row)
    start = np.asarray(points, dtype=float)
    end = np.roll(start, -1, axis=0)
    out = np.einsum("ij,ij->i", end - start, rows.direction[q])
    arc = rows.kind[q] == ARC
    if arc.any():
        c = rows.center[q][arc]
        radius = np.abs(rows.rho[q][arc])
        vs, ve = start[arc] - c, end[arc] - c
        turn = np.arctan2(ve[:, 1], ve[:, 0]) - np.arctan2(vs[:, 1], vs[:, 0])
        direction = np.sign(rows.sweep[q][arc])
        sampled = np.asarray(run_length)[arc] / np.maximum(radius, 1e-300)
        out[arc] = _arc_turn(direction * turn, sampled) * radius
    return out


def _along(rows: _Rows, q: int, a: np.ndarray, b: np.ndarray, sampled: float) -> float:
    """Exact distance along row ``q`` from ``a`` to ``b``, negative backwards.

    ``sampled`` is the length of that run on the sampled arrangement (:func:`_arc_turn`).
    """
    if rows.kind[q] == LINE:
        return float((b - a) @ rows.direction[q])
    c, radius = rows.center[q], abs(float(rows.rho[q]))
    turn = math.atan2(b[1] - c[1], b[0] - c[0]) - math.atan2(a[1] - c[1], a[0] - c[0])
    sign = float(np.sign(rows.sweep[q]))
    return float(_arc_turn(sign * turn, sampled / max(radius, 1e-300))) * radius


def _gap(rows: _Rows, q: int, point: np.ndarray) -> float:
    """Distance from ``point`` to the support (line or circle) of row ``q``."""
    if rows.kind[q] == LINE:
        return abs(float(cross2(point - rows.start[q], rows.direction[q])))
    return abs(float(np.hypot(*(point - rows.center[q]))) - abs(float(rows.rho[q])))


def _crossing(rows: _Rows, a: int, b: int, ends, guess, lengths, bound: float, sample: float):
    """The exact intersection of rows ``a`` and ``b`` where a run of ``a`` ends and one of ``b``
    starts, both going forward: the run of ``a`` from ``ends[0]``, that of ``b`` to ``ends[1]``.

    Of the intersections forward on both, the one nearest to ``guess`` (the sampled corner)
    if within ``bound``; farther, only when the two supports stay closer than ``sample``
    between their two intersections (nearly tangent curves: the sampling cannot tell which
    crossing it saw). None if there is none.
    """
    ka, sa = _support(rows, a)
    kb, sb = _support(rows, b)
    pts = intersect_supports(ka, sa, kb, sb)
    ok = [
        c
        for c in pts
        if _along(rows, a, ends[0], c, lengths[0]) > 0.0
        and _along(rows, b, c, ends[1], lengths[1]) > 0.0
    ]
    if not ok:
        return None
    best = min(ok, key=lambda c: float(np.hypot(*(c - guess))))
    if float(np.hypot(*(best - guess))) <= bound:
        return best
    if len(pts) == 2:
        m = 0.5 * (pts[0] + pts[1])
        if ka == ARC:
            v = m - sa[0]
            norm = float(np.hypot(*v))
            m = sa[0] + sa[1] * v / norm if norm > 0 else m
        if _gap(rows, b, m) <= sample:
            return best
    return None


def _fix_reversed(rows: _Rows, run_row, points, guesses, run_length, vraw, vinv, tol, bound):
    """Mend the runs whose exact ends are in the wrong order along their row.

    The sampled arrangement can hold a tiny run on a row whose exact ends, refined onto the
    exact curves (:func:`_refine`, the intersection nearest to the sampled corner), are in
    the wrong order, typically just after a smooth join where the next curve crosses the
    row within the sampling error of the join. Kept, an arc run would turn by almost a
    whole turn: a circle round the region, which every later offset keeps, and whose last
    shape holds singularities out of the domain.

    The crossing at the end of the run (or at its start, when the end is a join of the raw
    loop) is chosen again among the exact intersections that keep both runs going forward
    (:func:`_crossing`); failing that, the run goes and its neighbours meet at their own
    crossing (at the run's middle if they have none forward). Such a corner is no join of the
    raw loop, and touches the invalid loop either end of the run touched.

    Only arc runs are mended: a line keeps its direction whatever its ends (a piece of a line
    that the offset turned round is one too). Two runs are left as they are
    (:func:`_loop_from_runs` keeps their direction).

    Returns
    -------
    run_row, points, run_length, vraw, vinv : the runs, mended.
    """
    runs = _Runs(
        list(run_row),
        [np.asarray(p, dtype=float) for p in points],
        [np.asarray(p, dtype=float) for p in guesses],
        list(run_length),
        list(vraw),
        list(vinv),
    )
    for _ in range(3 * len(runs.row)):
        if len(runs.row) <= 2:
            break
        along = _exact_turns(rows, runs.row, np.array(runs.points), runs.length)
        bad = np.flatnonzero((rows.kind[np.asarray(runs.row)] == ARC) & (along < 0.0))
        if bad.size == 0:
            break
        r = int(bad[np.argmin(along[bad])])
        if not _recrossed(rows, runs, r, bound=bound, sample=tol.sample):
            _drop_run(rows, runs, r, bound=bound, sample=tol.sample)
    return runs.row, runs.points, runs.length, np.asarray(runs.vraw), np.asarray(runs.vinv)


@dataclass(frozen=True, eq=False)
class _Runs:
    """The runs of one ring as :func:`_fix_reversed` mends them (the lists change in place):
    row, corner point, sampled corner, length, raw join and invalid loop of each run."""

    row: list
    points: list
    guesses: list
    length: list
    vraw: list
    vinv: list

    def crossing(self, rows: _Rows, i: int, j: int, guess, bound: float, sample: float):
        """:func:`_crossing` of runs ``i`` and ``j``, between ``i``'s start and the next run's."""
        k = (j + 1) % len(self.row)
        ends = (self.points[i], self.points[k])
        lengths = (self.length[i], self.length[j])
        return _crossing(rows, self.row[i], self.row[j], ends, guess, lengths, bound, sample)

    def drop(self, r: int) -> None:
        for seq in (self.row, self.points, self.guesses, self.length, self.vraw, self.vinv):
            del seq[r]


def _recrossed(rows: _Rows, runs: _Runs, r: int, *, bound: float, sample: float) -> bool:
    """Choose the crossing at the end of run ``r`` again (or at its start when the end is a
    join of the raw loop) so that both runs go forward; False when there is none."""
    r1 = (r + 1) % len(runs.row)
    if runs.vraw[r1] < 0:
        c = runs.crossing(rows, r, r1, runs.guesses[r1], bound, sample)
        if c is not None:
            runs.points[r1] = c
            return True
    if runs.vraw[r] < 0:
        c = runs.crossing(rows, r - 1, r, runs.guesses[r], bound, sample)
        if c is not None:
            runs.points[r] = c
            return True
    return False


def _drop_run(rows: _Rows, runs: _Runs, r: int, *, bound: float, sample: float) -> None:
    """Remove run ``r``: its neighbours meet at their own crossing (at its middle if they have
    none forward), a corner that touches the invalid loop either end of the run touched."""
    r1 = (r + 1) % len(runs.row)
    p, nx = runs.row[r - 1], runs.row[r1]
    guess = 0.5 * (runs.guesses[r] + runs.guesses[r1])
    joined = runs.crossing(rows, r - 1, r1, guess, bound, sample) if p != nx else None
    runs.points[r1] = 0.5 * (runs.points[r] + runs.points[r1]) if joined is None else joined
    runs.guesses[r1] = guess
    runs.vinv[r1] = runs.vinv[r] if runs.vinv[r] >= 0 else runs.vinv[r1]
    runs.vraw[r1] = -1
    runs.drop(r)
    if p == nx:
        # The neighbours are one row: one run.
        s = (r - 1) % len(runs.row)
        t = (s + 1) % len(runs.row)
        runs.length[s] += runs.length[t]
        runs.drop(t)


def _ring_runs(seg_row: np.ndarray, seg_len: np.ndarray, merge: float):
    """Runs of one raw row along a ring, runs shorter than ``merge`` absorbed.

    Returns
    -------
    first, row, length : lists
        Per run: the ring vertex it starts at, its raw row and its length.
    """
    k = seg_row.size
    bounds = np.flatnonzero(seg_row != np.roll(seg_row, 1))
    if bounds.size == 0:
        return [0], [int(seg_row[0])], [float(seg_len.sum())]
    csum = np.concatenate([[0.0], np.cumsum(np.concatenate([seg_len, seg_len]))])
    ends = np.r_[bounds[1:], bounds[0] + k]
    runs = [
        [int(b), int(seg_row[b]), float(csum[e] - csum[b])]
        for b, e in zip(bounds, ends, strict=True)
    ]
    while len(runs) > 1:
        i = min(range(len(runs)), key=lambda j: runs[j][2])
        if runs[i][2] >= merge:
            break
        # The previous run takes over the tiny one; equal neighbours then merge.
        runs[i - 1][2] += runs[i][2]
        del runs[i]
        i = (i - 1) % len(runs)
        n = (i + 1) % len(runs)
        if len(runs) > 1 and runs[i][1] == runs[n][1]:
            runs[i][2] += runs[n][2]
            del runs[n]
    return [r[0] for r in runs], [r[1] for r in runs], [r[2] for r in runs]


def _fast_path(raws, rows: _Rows, tol: OffsetTolerance):
    """Without crossings the raw loops are the valid loops: no splitting needed."""
    import shapely

    if not all(r.proper for r in raws):
        return None
    rings = []
    for raw in raws:
        pts, _ = raw.sample(tol.sample)
        area = 0.5 * float(cross2(pts, np.roll(pts, -1, axis=0)).sum())
        perimeter = float(np.hypot(*(np.roll(pts, -1, axis=0) - pts).T).sum())
        if (area <= 0) != raw.hole or 2.0 * abs(area) < tol.sliver * perimeter:
            return None
        rings.append(np.vstack([pts, pts[:1]]))
    if not shapely.is_simple(closed_rings([r[:-1] for r in rings])):
        return None
    if len(rings) > 1:
        # Loops may pass through each other without touching (concentric circles): the
        # winding number just left of every loop must still be 1.
        a = np.concatenate([r[:-1] for r in rings])
        b = np.concatenate([r[1:] for r in rings])
        probes = []
        for r in rings:
            j = int(np.argmax(np.hypot(*(r[1:] - r[:-1]).T)))
            chord = r[j + 1] - r[j]
            probes.append(
                0.5 * (r[j] + r[j + 1]) + 10.0 * tol.contact * rot90(chord / np.hypot(*chord))
            )
        if np.any(winding_numbers(np.array(probes), a, b) != 1):
            return None
    loops, vertex_raw, vertex_invalid = [], [], []
    base = 0
    for raw in raws:
        m = len(raw)
        sel = np.arange(base, base + m)
        arc = raw.kind == ARC
        loops.append(
            OffsetLoop(
                raw.kind,
                raw.start,
                raw.end,
                np.where(arc[:, None], raw.center, np.nan),
                np.where(arc, raw.rho, 0.0),
                np.where(arc, raw.sweep, 0.0),
                rows.origin[sel],
                rows.source[sel],
                raw.hole,
                raw.tangent,
                raw.rounded,
            )
        )
        vertex_raw.append(sel)
        vertex_invalid.append(np.full(m, -1))
        base += m
    return Resolution(
        tuple(loops),
        (tuple(range(len(raws))),),
        tuple(vertex_raw),
        tuple(vertex_invalid),
        (),
        np.full(base, -1),
    )


def resolve(
    raws: Sequence[RawLoop],
    sources: Sequence[OffsetLoop],
    distance: float,
    tol: OffsetTolerance,
    step: int,
) -> Resolution | None:
    """Split the raw loops of one region at their intersections and keep the valid pieces.

    The steps of §6.1: the arrangement of the raw loops and the winding number of each face
    (:func:`_arrangement`), the valid pieces (:func:`_valid_pieces`), the invalid loops that
    hold the rest (:func:`_invalid_regions`), the valid rings mapped back to the raw rows
    (:func:`_ring_loops`) and the invalid loops' records (:func:`_invalid_loops`).

    Parameters
    ----------
    raws : sequence of RawLoop
        The pair-wise offsets of the region's loops, outer loop first.
    sources : sequence of OffsetLoop
        The region's loops before the offset (same order).
    distance : float
        The offset distance.
    step : int
        Index of the offset step (recorded on the invalid loops).

    Returns
    -------
    Resolution or None
        None when nothing valid is left: the region has vanished.
    """
    raws = list(raws)
    if len(raws) == 0 or len(raws[0]) == 0:
        return None
    rows = _concat(raws, sources)
    fast = _fast_path(raws, rows, tol)
    if fast is not None:
        return fast
    arrangement = _arrangement(raws, tol)
    if arrangement is None:
        return None
    pieces = _valid_pieces(arrangement, sources, distance=distance, tol=tol)
    if pieces is None:
        return None
    regions = _invalid_regions(raws, sources, arrangement, pieces, tol=tol)
    rings = _ring_loops(rows, arrangement, regions, tol)
    if not rings.components:
        return None
    join_invalid, inv_loops = _invalid_loops(rows, regions, rings, tol=tol, step=step)
    return Resolution(
        tuple(rings.loops),
        rings.components,
        tuple(rings.vertex_raw),
        tuple(rings.vertex_invalid),
        inv_loops,
        join_invalid,
    )


@dataclass(frozen=True, eq=False)
class _Arrangement:
    """The raw loops' sampled segments and the faces of their arrangement (§6.1).

    Attributes
    ----------
    seg_a, seg_b : (s, 2) float
        Ends of every sampled segment.
    seg_row : (s,) int
        The raw row (over all loops, :class:`_Rows`) each segment samples.
    faces : (f,) shapely.Polygon
        Faces of positive area.
    areas : (f,) float
    reps : (f, 2) float
        A point inside each face.
    winding : (f,) int
        Winding number of the raw loops round each face.
    """

    seg_a: np.ndarray
    seg_b: np.ndarray
    seg_row: np.ndarray
    faces: np.ndarray
    areas: np.ndarray
    reps: np.ndarray
    winding: np.ndarray


def _arrangement(raws: Sequence[RawLoop], tol: OffsetTolerance) -> _Arrangement | None:
    """The faces of the noded raw loops with their winding numbers; None if there are none."""
    import shapely

    seg_a, seg_b, seg_row, rings = [], [], [], []
    base = 0
    for raw in raws:
        if len(raw) == 0:
            continue
        pts, row = raw.sample(tol.sample)
        seg_a.append(pts)
        seg_b.append(np.roll(pts, -1, axis=0))
        seg_row.append(row + base)
        rings.append(np.vstack([pts, pts[:1]]))
        base += len(raw)
    a, b = np.concatenate(seg_a), np.concatenate(seg_b)
    noded = shapely.union_all(closed_rings([r[:-1] for r in rings]), grid_size=tol.grid)
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    if faces.size == 0:
        return None
    areas = shapely.area(faces)
    faces, areas = faces[areas > 0], areas[areas > 0]
    if faces.size == 0:
        return None
    reps = shapely.get_coordinates(shapely.point_on_surface(faces))
    w = winding_numbers(reps, a, b)
    return _Arrangement(a, b, np.concatenate(seg_row), faces, areas, reps, w)


@dataclass(frozen=True, eq=False)
class _Pieces:
    """The valid pieces of an arrangement, and the faces found to be invalid so far."""

    valid: np.ndarray
    invalid_faces: list


def _valid_pieces(
    arrangement: _Arrangement, sources: Sequence[OffsetLoop], *, distance: float, tol
) -> _Pieces | None:
    """The faces of winding number >= 1 that are truly valid (§6.1); None if none is left."""
    import shapely

    faces, areas, w = arrangement.faces, arrangement.areas, arrangement.winding
    # Tiny invalid faces are kept: they keep the invalid pieces they join connected.
    valid_faces = faces[(w >= 1) & (areas > tol.sliver * tol.sliver)]
    invalid_faces = list(faces[w <= -1])
    if valid_faces.size == 0:
        return None
    # A piece with the valid orientation that lies within d of the previous boundary, or out of
    # the region before, is an invalid loop all the same (Choi & Park's tangential-circle test).
    # Faces are tested one by one first: the spike of a mitre between nearly antiparallel
    # lines reaches out of the region, joined to the valid region it starts from.
    rings_before = [s.sample(tol.sample) for s in sources]
    previous = closed_rings(rings_before)
    region_before = shapely.Polygon(rings_before[0], rings_before[1:])
    shapely.prepare(region_before)

    def spurious(pieces):
        inside = shapely.point_on_surface(pieces)
        near = shapely.distance(inside, previous) < distance * (1.0 - 1e-3)
        return near | ~shapely.contains(region_before, inside)

    out = spurious(valid_faces)
    invalid_faces.extend(valid_faces[out])
    valid_faces = valid_faces[~out]
    if valid_faces.size == 0:
        return None
    valid = shapely.get_parts(shapely.union_all(valid_faces))
    out = spurious(valid)
    invalid_faces.extend(valid[out])
    valid = valid[~out]
    # Pieces thinner than the sampling deviation are below what the arrangement resolves:
    # their exact curves may well have crossed (a lens between nearly tangent arcs, whose
    # exact loop turns the wrong way round). They are part of the invalid loops they join
    # (which then count as one); slivers thinner still are dropped.
    width = 2.0 * shapely.area(valid) / np.maximum(shapely.length(valid), 1e-300)
    invalid_faces.extend(valid[(width > tol.sliver) & (width <= tol.sample)])
    valid = valid[width > tol.sample]
    if valid.size == 0:
        return None
    return _Pieces(valid, invalid_faces)


@dataclass(frozen=True, eq=False)
class _InvalidRegions:
    """The valid polygons and the invalid regions round them, grouped into invalid loops.

    Attributes
    ----------
    valid : (p,) shapely.Polygon
        Oriented, holes that hold no hole of the region before filled.
    invalid : (i,) shapely.Polygon
    tree : shapely.STRtree
        Of ``invalid``.
    label : (i,) int
        The invalid loop of each invalid polygon, 0..count-1.
    left, right : (t,) int
        Pairs of invalid polygons within contact of each other (empty under two polygons).
    count : int
    """

    valid: np.ndarray
    invalid: np.ndarray
    tree: object
    label: np.ndarray
    left: np.ndarray
    right: np.ndarray
    count: int


def _invalid_regions(
    raws: Sequence[RawLoop],
    sources: Sequence[OffsetLoop],
    arrangement: _Arrangement,
    pieces: _Pieces,
    *,
    tol: OffsetTolerance,
) -> _InvalidRegions:
    """The pockets added to the invalid faces, the invalid loops labelled (theorem of §6)."""
    import shapely

    # An inward offset makes no new hole: the complement only grows, so every hole of the
    # offset holds a hole of the region before it. The theorem of §6 takes the same for the
    # valid and invalid loops together. Pieces of w = 0 that hold no hole of the region before
    # (a hole's corner cut off by another hole's offset, a knot of tiny edges) are pockets:
    # parts of the invalid loop around them. A hole of the valid region that holds none is
    # filled.
    hole_points = [s.start[0] for s in sources if s.hole]
    hole_segments = []
    for raw in raws:
        if raw.hole and len(raw):
            pts, _ = raw.sample(tol.sample)
            hole_segments.append((pts, np.roll(pts, -1, axis=0)))
    zero = arrangement.winding == 0
    pockets = _pockets(arrangement.faces[zero], arrangement.reps[zero], hole_segments)
    invalid_faces = [*pieces.invalid_faces, *pockets]
    valid = np.array([_filled(p, hole_points) for p in pieces.valid], dtype=object)
    valid = shapely.orient_polygons(valid)
    invalid = (
        shapely.get_parts(shapely.union_all(invalid_faces))
        if invalid_faces
        else np.empty(0, dtype=object)
    )
    invalid = invalid[shapely.area(invalid) > 0] if invalid.size else invalid
    tree = shapely.STRtree(invalid)
    # Invalid pieces that touch one another at a point are one invalid loop: the theorem
    # counts the places where the whole of it touches the valid region.
    label = np.arange(invalid.size)
    left = right = np.zeros(0, dtype=np.int64)
    if invalid.size > 1:
        left, right = tree.query(invalid, predicate="dwithin", distance=tol.contact)
        label = _components(invalid.size, left, right)
    count = int(label.max()) + 1 if invalid.size else 0
    return _InvalidRegions(valid, invalid, tree, label, left, right, count)


@dataclass(frozen=True, eq=False)
class _RingLoops:
    """The valid rings as offset loops, with what each corner comes from (see Resolution).

    ``contacts[j]`` lists the points where the valid rings touch invalid loop ``j``.
    """

    loops: list[OffsetLoop]
    components: tuple[tuple[int, ...], ...]
    vertex_raw: list[np.ndarray]
    vertex_invalid: list[np.ndarray]
    contacts: list[list[np.ndarray]]


@dataclass(frozen=True, eq=False)
class _Rings:
    """Every vertex of the valid rings, stacked, with the raw row under each edge."""

    verts: list[np.ndarray]
    hole: list[bool]
    component: list[int]
    vertices: np.ndarray
    following: np.ndarray
    offsets: np.ndarray
    mid_row: np.ndarray
    v_touch: list[list[int]]
    m_touch: list[list[int]]


def _rings(arrangement: _Arrangement, regions: _InvalidRegions, tol: OffsetTolerance) -> _Rings:
    """The rings of the valid polygons, each edge's raw row and which invalid loops they touch."""
    import shapely

    ring_coords, ring_hole, ring_comp = [], [], []
    for ci, poly in enumerate(regions.valid):
        ring_coords.append(shapely.get_coordinates(poly.exterior))
        ring_hole.append(False)
        ring_comp.append(ci)
        for interior in poly.interiors:
            ring_coords.append(shapely.get_coordinates(interior))
            ring_hole.append(True)
            ring_comp.append(ci)
    verts = [c[:-1] for c in ring_coords]
    all_v = np.concatenate(verts)
    all_n = np.concatenate([np.roll(v, -1, axis=0) for v in verts])
    mids = 0.5 * (all_v + all_n)
    seg_a, seg_b = arrangement.seg_a, arrangement.seg_b
    seg_tree = shapely.STRtree(shapely.linestrings(np.stack([seg_a, seg_b], axis=1)))
    e = 4.0 * tol.grid
    boxes = shapely.box(mids[:, 0] - e, mids[:, 1] - e, mids[:, 0] + e, mids[:, 1] + e)
    pairs = seg_tree.query(boxes)
    owner = _nearest_segments(mids, pairs, seg_a, seg_b)
    missing = owner < 0
    if missing.any():
        near = seg_tree.query_nearest(shapely.points(mids[missing]))
        owner[np.flatnonzero(missing)[near[0]]] = near[1]
    # Where the valid rings touch the invalid regions.
    count, label = regions.invalid.size, regions.label
    return _Rings(
        verts,
        ring_hole,
        ring_comp,
        all_v,
        all_n,
        np.cumsum([0] + [len(v) for v in verts]),
        arrangement.seg_row[owner],
        _touching(regions.tree, all_v, tol.contact, count, label),
        _touching(regions.tree, mids, tol.contact, count, label),
    )


def _ring_loops(
    rows: _Rows, arrangement: _Arrangement, regions: _InvalidRegions, tol: OffsetTolerance
) -> _RingLoops:
    """The valid rings mapped back to the raw rows: one offset loop per ring (§6.1)."""
    rings = _rings(arrangement, regions, tol)
    loops, vertex_raw, vertex_invalid = [], [], []
    contacts: list[list[np.ndarray]] = [[] for _ in range(regions.count)]
    bound = max(1e3 * tol.contact, 50.0 * tol.sample)
    comp_loops: dict[int, list[int]] = {}
    for ri, v in enumerate(rings.verts):
        lo, hi = rings.offsets[ri], rings.offsets[ri + 1]
        s_row = rings.mid_row[lo:hi]
        s_len = np.hypot(*(rings.following[lo:hi] - v).T)
        first, run_row, run_len = _ring_runs(s_row, s_len, tol.merge)
        _ring_contacts(v, rings.v_touch[lo:hi], rings.m_touch[lo:hi], contacts)
        if len(run_row) == 1 and not _is_closed_row(rows, run_row[0]):
            continue
        pts, vraw, vinv = _ring_corners(
            rows, v, first, run_row, touch=rings.v_touch[lo:hi], bound=bound, tol=tol
        )
        run_row, pts, run_len, vraw, vinv = _fix_reversed(
            rows, run_row, pts, [v[j % len(v)] for j in first], run_len, vraw, vinv, tol, bound
        )
        if len(run_row) == 1 and not _is_closed_row(rows, run_row[0]):
            continue
        loops.append(_loop_from_runs(rows, run_row, pts, run_len, rings.hole[ri]))
        vertex_raw.append(vraw)
        vertex_invalid.append(vinv)
        comp_loops.setdefault(rings.component[ri], []).append(len(loops) - 1)
    components = tuple(tuple(ls) for ls in comp_loops.values() if not loops[ls[0]].hole)
    return _RingLoops(loops, components, vertex_raw, vertex_invalid, contacts)


def _ring_contacts(v: np.ndarray, v_touch, m_touch, contacts: list[list[np.ndarray]]) -> None:
    """Add to ``contacts`` this ring's contacts with each invalid region: one per stretch of
    touching vertices (vertex j and j + 1 both touching, and the edge between them too)."""
    k = len(v)
    by_inv: dict[int, list[int]] = {}
    for j in range(k):
        for inv in v_touch[j]:
            by_inv.setdefault(inv, []).append(j)
    for inv, touching in by_inv.items():
        members = set(touching)
        linked = [j for j in touching if (j + 1) % k in members and inv in m_touch[j]]
        if len(linked) == k:
            contacts[inv].append(v[touching[0]])
            continue
        into = {(j + 1) % k for j in linked}
        contacts[inv].extend(v[j] for j in touching if j not in into)


def _ring_corners(rows: _Rows, v: np.ndarray, first, run_row, *, touch, bound: float, tol):
    """The corner of each run of a ring on the exact rows, its raw join and invalid loop.

    Returns the (r, 2) corner points, the raw row whose start each corner is (-1 for a
    crossing) and the invalid loop each crossing touches (-1 for none).
    """
    k = len(v)
    n_runs = len(run_row)
    pts = np.empty((n_runs, 2))
    vraw = np.full(n_runs, -1)
    vinv = np.full(n_runs, -1)
    for r in range(n_runs):
        q, p = run_row[r], run_row[r - 1]
        j = first[r] % k
        guess = v[j]
        if n_runs == 1:
            pts[r] = rows.start[q] if rows.next[q] == q else guess
            vraw[r] = q if rows.next[q] == q else -1
        elif rows.next[p] == q and np.hypot(*(guess - rows.start[q])) <= 10 * tol.contact:
            pts[r] = rows.start[q]
            vraw[r] = q
        else:
            # The sampled corner's turn, when it is clear (the crossing of a lens).
            a_in, a_out = guess - v[j - 1], v[(j + 1) % k] - guess
            sense = float(cross2(a_in, a_out))
            clear = abs(sense) > 1e-3 * float(np.hypot(*a_in) * np.hypot(*a_out))
            pts[r] = _refine(rows, p, q, guess, bound, math.copysign(1.0, sense) * clear)
        if vraw[r] < 0 and touch[j]:
            vinv[r] = touch[j][0]
    return pts, vraw, vinv


def _invalid_loops(rows: _Rows, regions: _InvalidRegions, rings: _RingLoops, *, tol, step: int):
    """The invalid region of each raw join that is no valid corner, and the invalid loops.

    Returns
    -------
    join_invalid : (n,) int
    invalid_loops : tuple of InvalidLoop
    """
    import shapely

    invalid, label, n_inv = regions.invalid, regions.label, regions.count
    contacts = list(rings.contacts)
    used = np.zeros(len(rows.kind), bool)
    for vr in rings.vertex_raw:
        used[vr[vr >= 0]] = True
    join_invalid = np.full(len(rows.kind), -1)
    if invalid.size:
        free = np.flatnonzero(~used)
        hits = _touching(regions.tree, rows.start[free], tol.contact, invalid.size, label)
        for row, h in zip(free.tolist(), hits, strict=True):
            if h:
                join_invalid[row] = h[0]
    # Two places or more: count them again as the connected pieces of the intersection of
    # the closed regions (the vertex count can split one place in two in knots of tiny edges).
    many = [j for j in range(n_inv) if len(contacts[j]) >= 2]
    if many:
        valid_all = shapely.union_all(regions.valid)
        for j in many:
            touch = shapely.intersection(shapely.union_all(invalid[label == j]), valid_all)
            contacts[j] = _places(touch, tol.contact)
    # chi of each invalid loop: its pieces with their holes, less the points where they touch.
    inv_chi = np.zeros(n_inv, np.int64)
    for j, poly in zip(label.tolist(), invalid, strict=True):
        inv_chi[j] += 1 - len(poly.interiors)
    if invalid.size > 1:
        touching = regions.left < regions.right
        np.subtract.at(inv_chi, label[regions.left[touching]], 1)
    inv_loops = tuple(
        InvalidLoop(
            step,
            tuple(
                shapely.get_coordinates(r)
                for poly in invalid[label == j]
                for r in (poly.exterior, *poly.interiors)
            ),
            np.array(contacts[j]).reshape(-1, 2),
            int(inv_chi[j]),
        )
        for j in range(n_inv)
    )
    return join_invalid, inv_loops


def closed_rings(rings: Sequence[np.ndarray]):
    """A shapely MultiLineString of closed polylines ``(k, 2)`` (first point not repeated)."""
    import shapely

    closed = [np.vstack([r, r[:1]]) for r in rings]
    index = np.repeat(np.arange(len(closed)), [len(c) for c in closed])
    lines = shapely.linestrings(np.concatenate(closed), indices=index)
    return shapely.multilinestrings(lines)


def _pockets(zero, reps, hole_segments) -> list:
    """Faces of winding number 0 that are no hole: pockets of the pair-wise offset.

    A face of w = 0 lies in exactly one grown hole (the inside of one hole's offset loop) or
    outside every loop. Each hole of the region before keeps one hole: the largest connected
    (edge to edge) piece of w = 0 in its offset. Every other piece is a pocket: a hole's corner
    cut off by another hole's offset, a knot of tiny edges, a gap between swallowtails.
    """
    import shapely

    if zero.size == 0:
        return []
    owner = np.full(zero.size, -1)
    for k, (a, b) in enumerate(hole_segments):
        owner[winding_numbers(reps, a, b) == -1] = k
    label = np.arange(zero.size)
    if zero.size > 1:
        tree = shapely.STRtree(zero)
        left, right = tree.query(zero, predicate="intersects")
        pair = left < right
        left, right = left[pair], right[pair]
        shared = shapely.length(
            shapely.intersection(shapely.boundary(zero[left]), shapely.boundary(zero[right]))
        )
        edge = shared > 0
        label = _components(zero.size, left[edge], right[edge])
    area = shapely.area(zero)
    legit = set()
    for k in range(len(hole_segments)):
        mine = np.flatnonzero(owner == k)
        if mine.size:
            totals: dict[int, float] = {}
            for j in mine:
                totals[label[j]] = totals.get(label[j], 0.0) + area[j]
            legit.add(max(totals, key=lambda lab: totals[lab]))
    return [f for f, lab in zip(zero, label, strict=True) if lab not in legit]


def _holds(ring, points) -> bool:
    """True when the closed ring encloses one of ``points``."""
    from shapely.geometry import Point, Polygon

    inside = Polygon(ring)
    return any(inside.contains(Point(p)) for p in points)


def _filled(polygon, hole_points):
    """``polygon`` without the holes that hold none of ``hole_points``."""
    from shapely.geometry import Polygon

    if not polygon.interiors:
        return polygon
    kept = [ring for ring in polygon.interiors if _holds(ring, hole_points)]
    if len(kept) == len(polygon.interiors):
        return polygon
    return Polygon(polygon.exterior, kept)


def _is_closed_row(rows: _Rows, q: int) -> bool:
    return rows.kind[q] == ARC and abs(abs(rows.sweep[q]) - 2.0 * math.pi) < 1e-6


def _nearest_segments(points, pairs, seg_a, seg_b) -> np.ndarray:
    """For each point, the candidate segment (from a tree query) nearest to it, or -1."""
    owner = np.full(len(points), -1)
    if pairs.shape[1] == 0:
        return owner
    pi, si = pairs
    a, b, p = seg_a[si], seg_b[si], points[pi]
    d = b - a
    t = np.clip(
        np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0
    )
    dist = np.hypot(*(p - a - t[:, None] * d).T)
    order = np.lexsort((si, dist, pi))
    pi_s = pi[order]
    firsts = np.flatnonzero(np.r_[True, pi_s[1:] != pi_s[:-1]])
    owner[pi_s[firsts]] = si[order][firsts]
    return owner


def _touching(tree, points: np.ndarray, distance: float, count: int, label) -> list[list[int]]:
    """Invalid loops (labels of the tree's geometries) within ``distance`` of each point."""
    import shapely

    out: list[list[int]] = [[] for _ in range(len(points))]
    if count == 0 or len(points) == 0:
        return out
    pi, gi = tree.query(shapely.points(points), predicate="dwithin", distance=distance)
    for p, g in zip(pi.tolist(), label[gi].tolist(), strict=True):
        if g not in out[p]:
            out[p].append(g)
    return out


def _places(geometry, distance: float) -> list[np.ndarray]:
    """One point per connected piece of ``geometry`` (pieces closer than ``distance`` join)."""
    import shapely

    parts = shapely.get_parts(shapely.get_parts(geometry))
    parts = parts[~shapely.is_empty(parts)] if parts.size else parts
    if parts.size == 0:
        return []
    if parts.size == 1:
        return [shapely.get_coordinates(shapely.point_on_surface(parts[0]))[0]]
    tree = shapely.STRtree(parts)
    left, right = tree.query(parts, predicate="dwithin", distance=distance)
    label = _components(parts.size, left, right)
    return [
        shapely.get_coordinates(shapely.point_on_surface(parts[label == j][0]))[0]
        for j in range(int(label.max()) + 1)
    ]


def _components(count: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Connected components of ``count`` nodes joined by the edges ``left - right``: labels."""
    parent = list(range(count))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(left.tolist(), right.tolist(), strict=True):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([find(a) for a in range(count)], dtype=np.int64)
    return np.unique(roots, return_inverse=True)[1].reshape(-1)


def check_chi(before: int, resolution: Resolution, where, step: int) -> None:
    """The theorem of §6: chi rises by one per GIL (by ``m - chi`` per invalid loop).

    Parameters
    ----------
    before : int
        chi of the region before the offset.
    resolution : Resolution
        Its offset.
    where : (2,) float
        A point of the region, for the message.
    step : int
        The offset step, for the message.

    Raises
    ------
    InternalError
        When chi of the valid region is not chi before plus the invalid loops' changes.
    """
    predicted = before + sum(inv.chi_change for inv in resolution.invalid)
    if predicted != resolution.chi:
        gils = sum(inv.is_global for inv in resolution.invalid)
        raise AttemptError(
            f"offset step {step} near {format_point(where)}: chi went from {before} to "
            f"{resolution.chi} but the {gils} global invalid loop(s) predict {predicted}"
        )
