"""The whole pipeline as plain functions: domain -> singularities -> blocks -> mesh.

Each stage is its own module; this one only chains them, so that the CLI and the Python API
run exactly the same code.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from quadblock.errors import AttemptError, InternalError, OptionError, format_point
from quadblock.frame import Frame
from quadblock.geometry.domain import Domain
from quadblock.layers import LayerSpec, check_layers
from quadblock.layout.band import Band, banded_domain
from quadblock.layout.model import BlockLayout
from quadblock.options import MAX_ELEMENTS, check_element_count, check_options, check_region
from quadblock.patches import check_patch_names, check_patch_types, domain_patch_names
from quadblock.progress import ProgressCallback, stage
from quadblock.regions import MeshedRegions, region_patch_name, region_progress
from quadblock.results import MeshedDomain
from quadblock.singularity_model import Method, SingularitySet
from quadblock.sizing import DEFAULT_GROWTH, SizeField, resolve_size

if TYPE_CHECKING:
    from quadblock.layout import LayoutAttempt
    from quadblock.meshing.pipeline import MeshResult
    from quadblock.quality import QualityReport


def corner_notes(domain: Domain) -> list[str]:
    """Notes for the corners under 45°: eq. (3) gives them 0 elements, they are meshed as 1.

    Corners are numbered as :attr:`Domain.corners` lists them, from 1 (``quadblock info``).

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (tip,) = domains_from_dict({"outer": [[0, 0], [4, -0.5], [4, 0.5]]})
    >>> corner_notes(tip)
    ['corner 1 at (0, 0) is 14.3 deg, under 45 deg: eq. (3) gives 0 elements, meshed as 1']
    """
    return [
        f"corner {k} at {format_point(c.point)} is {c.angle_deg:.1f} deg, under 45 deg: "
        f"eq. (3) gives 0 elements, meshed as {c.n}"
        for k, c in enumerate(domain.corners, 1)
        if c.sharp
    ]


def _noted(layout: BlockLayout) -> BlockLayout:
    """``layout`` with the :func:`corner_notes` of its domain before its own notes."""
    notes = corner_notes(layout.domain)
    return replace(layout, notes=(*notes, *layout.notes)) if notes else layout


def decompose(
    domain: Domain,
    method: str = "ma",
    size: float | None = None,
    *,
    layers=None,
    progress: ProgressCallback | None = None,
) -> BlockLayout:
    """The validated multiblock decomposition of ``domain`` by ``method`` ("ma" or "offset").

    ``progress`` is told when the "singularities" and "partition" stages start and end
    (:mod:`quadblock.progress`). ``layers`` are bands of boundary layers, as :func:`mesh`
    takes them: the rest of the domain is decomposed and the bands are put back round it.

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (l_shape,) = domains_from_dict({"outer": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]})
    >>> len(decompose(l_shape).blocks)
    3
    """
    check_options(method=method, size=size)
    specs = check_layers(layers)
    h = resolve_size(domain, size)
    frame = Frame.of(domain)
    if not frame.is_identity:  # far from the origin: decompose it centred, move it back
        with frame.active():
            local = decompose(frame.local, method, h, layers=specs, progress=progress)
            return frame.layout(local)
    band = _check_layer_patches(specs, [domain])[0] if specs else None
    # The layouts that mesh() tries, in its order: a method that cannot locate the
    # singularities gives the fallback, and a rest layout the band does not fit (a vertex on
    # a C's step end) gives way to the next.
    _, layouts = _attempts(domain if band is None else band.rest, h, method, progress)
    with stage(progress, "partition"):
        for layout, *_ in layouts:
            if band is None:
                return _noted(layout)
            try:
                return _noted(band.layout(layout))
            except AttemptError:
                continue
    raise InternalError("no layout of the rest fits the band, not even the fallback's")


def mesh(
    source,
    method: str = "auto",
    size: float | None = None,
    smooth: str = "laplace",
    region: int | None = None,
    *,
    sizes: Mapping[str, float] | None = None,
    growth: float = DEFAULT_GROWTH,
    max_elements: int | None = MAX_ELEMENTS,
    patch_types: Mapping[str, str] | None = None,
    layers=None,
    progress: ProgressCallback | None = None,
) -> MeshedDomain | MeshedRegions:
    """Mesh a domain or a geometry file end to end and return the validated result.

    Every region of a file of several is meshed, with the same options, into one
    :class:`~quadblock.regions.MeshedRegions` (its ``mesh`` holds them all, block ids and patch
    names per region); ``region=K`` meshes only region K. One region gives a
    :class:`MeshedDomain`.

    Parameters
    ----------
    source : Domain, sequence of Domain, or str / PathLike of a geometry file
    method : {"auto", "ma", "offset"}
        Where the singularities come from: the medial axis (§5) or inward offsets (§6);
        ``"auto"`` (the default) meshes by both and keeps the better (:func:`better_method`),
        and the report's ``method_choice`` says which won and why.
    size : float, optional
        Target element size h (default: the domain's diagonal / 40).
    smooth : {"none", "laplace"}
        The adapted Laplacian smoothing of §7, or none.
    region : int, optional
        Mesh only this region (1-based) of a file (or sequence) that holds several; default:
        every region.
    sizes : mapping of str to float, optional
        Element sizes on boundary patches (named as ``quadblock info`` lists them, e.g.
        ``{"hole": 0.02}``), spread into the domain by ``growth`` and capped at ``size``
        (:class:`~quadblock.sizing.SizeField`): the edges are graded, the blocks follow.
        Of several regions, each takes the sizes of its own patches.
    growth : float
        How fast the size may grow away from a sized patch: neighbouring elements differ by
        this factor at most (default 1.2).
    max_elements : int or None
        Refuse, before any work, a size that would give more quads than this (estimated by
        :func:`estimated_elements`); None: no limit.
    patch_types : mapping of str to str, optional
        The type of named patches, ``{"hole1": "wall", "left": "inlet"}``: one of wall,
        patch, symmetryPlane, inlet, outlet. The others get theirs by convention
        (:mod:`quadblock.patches`: holes are walls); the writers carry them.
    layers : sequence of LayerSpec, or mapping of str to LayerSpec or dict, optional
        Bands of wall-normal boundary layers on patches (:class:`~quadblock.layers.
        LayerSpec`: first cell, growth ratio, count or thickness), ``{"airfoil": {"first":
        1e-5, "ratio": 1.15, "count": 30}}``: a patch that is a whole loop gets a ring of
        blocks (:mod:`quadblock.layout.band`), the rest of the domain is decomposed by
        ``method``, and the report measures the first cell and growth along the wall.
    progress : callable, optional
        Told when each stage starts and ends (:class:`~quadblock.progress.StageEvent`):
        "reading", "singularities", "partition", "meshing", "quality".

    Raises
    ------
    OptionError
        A bad option, named by its parameter (``size must be a positive number, not 0``),
        before any work; a name of ``sizes`` that no region has as a patch (the message lists
        the patches); or a size that would pass ``max_elements``.

    Examples
    --------
    >>> from quadblock.readers.json_format import domains_from_dict
    >>> (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    >>> result = mesh(square, size=0.25)
    >>> result.quads.shape, len(result.layout.blocks)
    ((16, 4), 1)
    """
    check_options(
        method=method,
        size=size,
        smooth=smooth,
        max_elements=max_elements,
        region=region,
        sizes=sizes,
        growth=growth,
    )
    specs = check_layers(layers)  # here, not in check_options: once per call
    types = check_patch_types(patch_types)
    domains = _regions(source, region, progress)
    bands = _check_layer_patches(specs, domains) if specs else [None] * len(domains)
    if types:  # the names are checked before any work, then every patch gets its type
        check_patch_names(types, _known_patches(domains), where="the domain")
    options = _MeshOptions(method, size, smooth, max_elements, sizes, growth, specs, tuple(bands))
    result = _mesh_regions(domains, options, progress)
    return result.with_patch_types(types) if types else result


@dataclass(frozen=True)
class _MeshOptions:
    """The checked options of :func:`mesh` as each region and each method takes them.

    ``layers`` are the checked specs, by the region's own patch names once it is alone;
    ``bands`` the bands the check built on each region (None for one without layers), which
    :func:`_meshed` takes when it meshes that region itself (not centred elsewhere).
    """

    method: str
    size: float | None
    smooth: str
    max_elements: int | None
    sizes: Mapping[str, float] | None
    growth: float
    layers: tuple[LayerSpec, ...]
    bands: tuple[Band | None, ...] = ()


def _mesh_regions(
    domains: list[Domain], options: _MeshOptions, progress: ProgressCallback | None
) -> MeshedDomain | MeshedRegions:
    """:func:`mesh` of the checked ``domains``: one region's result, or every region's."""
    if len(domains) == 1:
        return _mesh_domain(domains[0], options, progress)
    fields = _fields(domains, options.size, options.sizes, options.growth)
    for each, field in zip(domains, fields, strict=True):
        # every region's size is checked before any region is meshed
        check_element_count(each, field.size, options.max_elements, field)
    return MeshedRegions.of(
        [
            _mesh_domain(
                each,
                replace(
                    options,
                    sizes=_own_sizes(each, options.sizes, k, domains),
                    layers=_own_layers(each, options.layers, k, domains),
                    bands=options.bands[k - 1 : k],
                ),
                region_progress(progress, k, len(domains)),
            )
            for k, each in enumerate(domains, 1)
        ]
    )


def _mesh_domain(
    domain: Domain, options: _MeshOptions, progress: ProgressCallback | None
) -> MeshedDomain:
    """:func:`mesh` of one region: by both methods for "auto", centred when it lies far
    from the origin (:class:`~quadblock.frame.Frame`), else by :func:`_meshed`."""
    (field,) = _fields([domain], options.size, options.sizes, options.growth)
    if options.method == "auto":
        return _auto(domain, options, progress)
    check_element_count(domain, field.size, options.max_elements, field)
    frame = Frame.of(domain)
    if not frame.is_identity:  # far from the origin: mesh it centred, move the result back
        with frame.active():
            centred = replace(options, size=field.size, max_elements=None)
            local = _mesh_domain(frame.local, centred, progress)
        return frame.meshed(local)
    return _meshed(domain, field, options, progress)


@dataclass(frozen=True)
class _Meshing:
    """A layout and its mesh, as the steps of :func:`_meshed` hand them on.

    Attributes
    ----------
    layout : BlockLayout
    result : MeshResult
    attempt : LayoutAttempt or None
        The tracing choices that made ``layout``; None for the fallback decomposition and a
        layout with bands, which no later step remakes.
    partition_seconds : float
        The time spent making the layouts tried, the failed ones included.
    quality : QualityReport or None
        The quality of ``result``'s mesh once a step has measured it.
    """

    layout: BlockLayout
    result: MeshResult
    attempt: LayoutAttempt | None
    partition_seconds: float
    quality: QualityReport | None = None


def _meshed(
    domain: Domain, field: SizeField, options: _MeshOptions, progress: ProgressCallback | None
) -> MeshedDomain:
    """One region, centred, meshed by one method: the first layout that meshes, bettered
    by :func:`_bettered`, and its quality. With layers, the rest of the domain is
    decomposed, and each of its layouts meshed with the bands round it
    (:mod:`quadblock.layout.band`)."""
    import time

    from quadblock.quality import mesh_quality

    band = _band(domain, options)
    t0 = time.perf_counter()
    rest = domain if band is None else band.rest
    found, layouts = _attempts(rest, field.size, options.method, progress)
    located = time.perf_counter() - t0
    first = _first_meshing(layouts, field, band=band, smooth=options.smooth, progress=progress)
    best = _bettered(first, found, field=field, smooth=options.smooth, progress=progress)
    result = best.result
    t3 = time.perf_counter()
    with stage(progress, "quality", f"{result.mesh.n_quads} quads"):
        quality = best.quality if best.quality is not None else mesh_quality(result.mesh)
    seconds = {
        "singularities": located,
        "partition": best.partition_seconds,
        "intervals": result.timings.intervals,
        "transfinite": result.timings.transfinite,
        "smoothing": result.timings.smoothing,
        "validation": result.timings.validation,
        "quality": time.perf_counter() - t3,
    }
    return MeshedDomain(domain, found, best.layout, result.mesh, result.intervals, quality, seconds)


def _first_meshing(
    layouts: Iterator, field: SizeField, *, band: Band | None, smooth: str, progress
) -> _Meshing:
    """The first of ``layouts`` (``(layout, intervals, attempt)``) that meshes.

    A layout whose mesh fails (a block folds beyond untangling) gives way to the next valid
    layout, and at last to the fallback decomposition, which cannot fail; the note of the
    one kept says why the first failed.
    """
    import time

    first_error = None
    partition_seconds = 0.0
    while True:
        t1 = time.perf_counter()
        try:
            with stage(progress, "partition"):
                layout, intervals, attempt = next(layouts)
                if band is not None:  # its counts are assigned anew; no later repair of the rest
                    # (a rest layout that does not fit the band, a vertex on a C's step end,
                    # gives way to the next)
                    layout, intervals, attempt = band.layout(layout), None, None
            layout = _noted(layout)
            partition_seconds += time.perf_counter() - t1
            with stage(progress, "meshing", f"{len(layout.blocks)} blocks"):
                layout, result = _mesh_attempt(
                    layout, field, smooth=smooth, intervals=intervals, band=band, progress=progress
                )
        except AttemptError as exc:
            first_error = first_error or exc
            continue
        if first_error is not None:
            note = f"the mesh of an earlier layout failed: {first_error}"
            layout = replace(layout, notes=(*layout.notes, note))
        return _Meshing(layout, result, attempt, partition_seconds)


def _bettered(
    first: _Meshing, found: SingularitySet, *, field: SizeField, smooth: str, progress
) -> _Meshing:
    """``first`` or a better layout made from the same tracing choices: its sliver sheets
    collapsed, the located +/- pairs kept, +/- pairs added in distorted blocks; each is
    kept only when it meshes better (:func:`better_method`'s rule)."""
    attempt = first.attempt
    if attempt is None:
        return first
    h = field.size
    layout, result = _slivers_collapsed_if_better(first.layout, first.result, size=h, smooth=smooth)
    if attempt.cancel_within > 0 and any(
        "close together cancelled" in note for note in layout.notes
    ):
        with stage(progress, "meshing", "the located +/- pairs kept"):
            layout, result = _pairs_kept_if_better(
                found, layout, result, attempt, field=field, smooth=smooth
            )
        # When the kept pairs won, their layout has slivers of its own.
        layout, result = _slivers_collapsed_if_better(layout, result, size=h, smooth=smooth)
    quality = None
    if attempt.field == "harmonic":
        # The pairs' partition lines are the smooth field's separatrices.
        layout, result, quality = _pairs_added(
            layout, result, attempt, size=h, smooth=smooth, progress=progress
        )
    return replace(first, layout=layout, result=result, quality=quality)


def _band(domain: Domain, options: _MeshOptions) -> Band | None:
    """The band of ``options.layers`` on ``domain``: the one the check built when it was on
    this domain (of one region or several), else built here (a region centred by its frame)."""
    for built in options.bands:
        if built is not None and built.domain is domain:
            return built
    return banded_domain(domain, options.layers) if options.layers else None


def _check_layer_patches(specs, domains: list[Domain]) -> list:
    """Refuse, before any work, a layered patch that no region has, or one the band cannot
    be built on (:func:`~quadblock.layout.band.banded_domain` checks it on each region).

    Returns
    -------
    bands : list of Band or None
        Each region's band (None for one without layers): it is built here, once.
    """
    known = _known_patches(domains)
    for spec in specs:
        if spec.patch not in known:
            where = "of any region" if len(domains) > 1 else f"of {domains[0].name or 'the domain'}"
            raise OptionError(
                f"layers: {spec.patch!r} is not a patch {where}; the patches are {', '.join(known)}"
            )
    bands = []
    for k, each in enumerate(domains, 1):
        own = _own_layers(each, specs, k, domains)
        bands.append(banded_domain(each, own) if own else None)
    return bands


def _own_layers(domain: Domain, specs, k: int, domains: list[Domain]) -> tuple:
    """The layer specs of region ``k`` (``domain``), by its own patch names (as
    :func:`_own_sizes` takes the sizes)."""
    own = []
    for spec in specs or ():
        for name in domain_patch_names(domain):
            if spec.patch == name or (
                len(domains) > 1 and spec.patch == region_patch_name(k, name)
            ):
                own.append(replace(spec, patch=name))
    return tuple(own)


def _known_patches(domains: list[Domain]) -> list[str]:
    """The patch names a user may type: each region's own, and ``region<k>_<name>`` where
    there are several regions."""
    known = [name for d in domains for name in domain_patch_names(d)]
    if len(domains) > 1:
        for k, d in enumerate(domains, 1):
            known += [region_patch_name(k, name) for name in domain_patch_names(d)]
    return list(dict.fromkeys(known))


def _regions(source, region: int | None, progress: ProgressCallback | None) -> list[Domain]:
    """The domains to mesh: ``source`` itself, or its regions (all, or region ``region``)."""
    from quadblock.readers import read

    if isinstance(source, Domain):
        return [source]
    if isinstance(source, (list, tuple)):
        domains = list(source)
        if not domains:
            raise OptionError("source holds no domain")
    else:
        with stage(progress, "reading", str(source)):
            domains = read(source)
    if region is None:
        return domains
    check_region(region, len(domains))
    return [domains[region - 1]]


def _fields(domains: list[Domain], size, sizes, growth) -> list[SizeField]:
    """The size field of each region; a name of ``sizes`` must be a patch of one of them
    (or ``region<k>_<name>``, region k's alone, where there are several)."""
    known = _known_patches(domains)
    unknown = [name for name in sizes or () if name not in known]
    if unknown:
        where = "of any region" if len(domains) > 1 else f"of {domains[0].name or 'the domain'}"
        raise OptionError(
            f"sizes: {unknown[0]!r} is not a patch {where}; the patches are {', '.join(known)}"
        )
    return [
        SizeField.of(each, resolve_size(each, size), _own_sizes(each, sizes, k, domains), growth)
        for k, each in enumerate(domains, 1)
    ]


def _own_sizes(domain: Domain, sizes, k: int, domains: list[Domain]) -> dict | None:
    """The entries of ``sizes`` for region ``k`` (``domain``), by its own patch names: those
    it names as they are, and ``region<k>_<name>`` when there are several regions."""
    if not sizes:
        return None
    own = {}
    for name in domain_patch_names(domain):
        if name in sizes:
            own[name] = sizes[name]
        if len(domains) > 1 and region_patch_name(k, name) in sizes:
            own[name] = sizes[region_patch_name(k, name)]
    return own


def _attempts(domain: Domain, size: float, method: str, progress):
    """The located singularities and the generator of ``(layout, intervals)`` to try in turn.

    When the method cannot even locate the singularities (an attempt error of the medial
    axis or the offsets), the only layout is the fallback decomposition; the singularity
    set is then empty, and the note says why.
    """
    from quadblock.layout import block_layouts, fallback_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.singularities import locate_singularities

    try:
        with stage(progress, "singularities"):
            found = locate_singularities(domain, method=method, size=size)
    except AttemptError as exc:
        reason = f"the singularities could not be located: {exc}"
        empty = SingularitySet(domain, Method(method), size, ())
        fallback = fallback_attempt(
            domain, size, method=method, reason=reason, assign=assign_intervals
        )
        return empty, iter([(*fallback, None)])
    layouts = block_layouts(
        domain, found.singularities, size, method=method, assign=assign_intervals
    )
    return found, layouts


#: Sizes, as fractions of h, at which a fallback decomposition that folds at h is made again.
#: Its blocks fold where a thin block meets a curve (arc-star 150 by offset at diagonal / 30:
#: one quad of signed area -1e-6 unsmoothed); at diagonal / 29 and / 45 the same domain meshes.
FALLBACK_FINER = (0.8, 0.5)


def _mesh_attempt(
    layout: BlockLayout,
    field: SizeField,
    *,
    smooth: str,
    intervals,
    band: Band | None = None,
    progress=None,
):
    """``(layout, result)`` of :func:`~quadblock.meshing.pipeline.mesh_layout`.

    On the fallback layout, a mesh that fails after smoothing is made again without it; one
    that still fails is decomposed again at the finer sizes of :data:`FALLBACK_FINER` (the
    returned layout's note says which), and one that fails at all of them is a bug. With
    ``band``, ``layout`` is the band's round the fallback of its rest, and so is the remade one.
    """
    from quadblock.meshing.pipeline import mesh_layout

    size = field.size
    options = {"intervals": intervals, "progress": progress, "field": field}
    if not layout.method.endswith("+fallback"):
        return layout, mesh_layout(layout, size, smooth=smooth, **options)
    try:
        return layout, mesh_layout(layout, size, smooth=smooth, **options)
    except AttemptError as exc:
        first = exc
    if smooth != "none":
        try:
            result = mesh_layout(layout, size, smooth="none", **options)
        except AttemptError:
            pass
        else:
            note = f"the smoothed mesh of the fallback failed ({first}); it is left unsmoothed"
            return replace(layout, notes=(*layout.notes, note)), result
    return _finer_fallback(layout, size, smooth=smooth, failure=first, band=band, progress=progress)


def _finer_fallback(
    layout: BlockLayout, size: float, *, smooth: str, failure, band: Band | None, progress
):
    """The fallback decomposition of ``layout.domain`` made again at the sizes of
    :data:`FALLBACK_FINER` (uniform: a size field is not followed there), the first that
    meshes; ``InternalError`` when none does. With ``band``, the rest of the domain is
    decomposed again and the band put back round it: the layers are never dropped here."""
    from quadblock.layout.fallback import fallback_layout
    from quadblock.meshing.pipeline import mesh_layout

    method = layout.method.removesuffix("+fallback")
    for fraction in FALLBACK_FINER:
        finer = size * fraction
        try:
            if band is None:
                again = fallback_layout(layout.domain, finer, method=method)
            else:
                again = band.layout(fallback_layout(band.rest, finer, method=method))
            result = mesh_layout(again, finer, smooth=smooth, progress=progress)
        except AttemptError:
            continue
        note = (
            f"the fallback decomposition did not mesh at h = {size:.4g} ({failure}); it was "
            f"made again at h = {finer:.4g}"
        )
        return replace(again, notes=(*layout.notes, note)), result
    raise InternalError(f"the fallback decomposition did not mesh: {failure}")


#: What ``method="auto"`` compares, best first: the mesh that did not need the fallback; then
#: the higher minimum scaled Jacobian, counting every minimum of at least this as equal (both
#: are good there, and the share of square elements says more); then the larger share of
#: elements with scaled Jacobian above 0.95; then fewer blocks.
AUTO_GOOD_MINIMUM = 0.5


def _mesh_rank(layout: BlockLayout, summary: dict) -> tuple:
    """The rule of :data:`AUTO_GOOD_MINIMUM` as a key: the larger, the better mesh."""
    floor = min(summary["scaled_jacobian_min"], AUTO_GOOD_MINIMUM)
    share = summary["scaled_jacobian_pct_above_0.95"]
    return (not layout.method.endswith("+fallback"), round(floor, 3), share, -len(layout.blocks))


def better_method(results: dict) -> str:
    """The key of the best :class:`MeshedDomain` of ``results`` (method -> result) by the
    rule of :data:`AUTO_GOOD_MINIMUM`; ties go to the first key.
    """

    def key(name: str):
        return _mesh_rank(results[name].layout, results[name].quality.summary())

    return max(results, key=key)


def _auto(domain: Domain, options: _MeshOptions, progress) -> MeshedDomain:
    """Mesh ``domain`` by both methods and keep the better, with the comparison attached."""
    from quadblock.singularities import METHODS

    results = {m: _mesh_domain(domain, replace(options, method=m), progress) for m in METHODS}
    chosen = better_method(results)
    candidates = {
        m: {
            "fallback": r.layout.method.endswith("+fallback"),
            "scaled_jacobian_min": r.quality.summary()["scaled_jacobian_min"],
            "scaled_jacobian_pct_above_0.95": r.quality.summary()["scaled_jacobian_pct_above_0.95"],
            "blocks": len(r.layout.blocks),
            "seconds": sum(r.seconds.values()),
        }
        for m, r in results.items()
    }
    choice = {
        "asked": "auto",
        "chosen": chosen,
        "criterion": "no fallback, then the higher min scaled Jacobian (all >= "
        f"{AUTO_GOOD_MINIMUM} equal), then the larger share above 0.95, then fewer blocks",
        "candidates": candidates,
    }
    winner = results[chosen]
    seconds = {k: sum(r.seconds.get(k, 0.0) for r in results.values()) for k in winner.seconds}
    return replace(winner, method_choice=choice, seconds=seconds)


def _pairs_kept_if_better(found, layout, result, attempt, *, field: SizeField, smooth: str):
    """``(layout, result)``: the layout as it came, or the one with the located +/- pairs
    kept (the same tracing choices without cancelling), whichever meshes better by
    :func:`better_method`'s rule. Cancelling a close pair gives a simpler layout, but not
    always a better mesh: on a plate with a diamond hole, keeping the pairs gave min scaled
    Jacobian 0.86 and 92 % above 0.95 against 0.65 and 84 %. The note says which was kept.
    """
    from quadblock.layout import layout_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import mesh_layout

    kept = replace(attempt, cancel_within=0.0)
    size = field.size
    try:
        other, intervals = layout_attempt(
            found.domain,
            found.singularities,
            size,
            layout.method,
            kept,
            assign=assign_intervals,
        )
        other = _noted(other)
        other_result = mesh_layout(other, size, smooth=smooth, intervals=intervals, field=field)
    except AttemptError as exc:
        note = f"keeping the located +/- pairs gave no mesh ({exc}); they stay cancelled"
        return replace(layout, notes=(*layout.notes, note)), result
    from quadblock.quality import mesh_quality

    mine = mesh_quality(result.mesh).summary()
    theirs = mesh_quality(other_result.mesh).summary()
    figures = (
        f"min scaled Jacobian {theirs['scaled_jacobian_min']:.3f} and "
        f"{theirs['scaled_jacobian_pct_above_0.95']:.1f} % above 0.95 kept, against "
        f"{mine['scaled_jacobian_min']:.3f} and {mine['scaled_jacobian_pct_above_0.95']:.1f} % "
        "cancelled"
    )
    if _mesh_rank(other, theirs) > _mesh_rank(layout, mine):
        note = f"the located +/- pairs are kept, they mesh better: {figures}"
        return replace(other, notes=(*other.notes, note)), other_result
    note = f"the +/- pairs stay cancelled, keeping them meshes no better: {figures}"
    return replace(layout, notes=(*layout.notes, note)), result


def _slivers_collapsed_if_better(layout, result, *, size: float, smooth: str):
    """``(layout, result)``: the layout as it came, or one with its sliver sheets collapsed
    (:func:`~quadblock.layout.simplify.simplified_layout`, with its angle limit and without),
    whichever meshes best by :func:`better_method`'s rule; fewer blocks break a tie, so a
    simpler layout wins it. Merging two lines can leave a singularity with one wide sector
    instead of two: a layout without slivers but a worse mesh (the offset heptagon: 50 % above
    0.95 against 98 %), so the mesh decides.
    """
    from quadblock.layout.simplify import MAX_ANGLE_DEVIATION_DEG, simplified_layout
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import mesh_layout
    from quadblock.quality import mesh_quality

    if any(note.startswith("sliver sheets") for note in layout.notes):
        return layout, result  # this layout's slivers were tried already
    candidates: dict[int, tuple[BlockLayout, np.ndarray]] = {}
    for limit in (MAX_ANGLE_DEVIATION_DEG, None):
        simpler, intervals = simplified_layout(
            layout, result.intervals, size, assign=assign_intervals, max_deviation=limit
        )
        if simpler is not layout:
            candidates.setdefault(len(simpler.blocks), (simpler, intervals))
    if not candidates:
        return layout, result
    mine = mesh_quality(result.mesh).summary()
    best = (layout, result, mine)
    for simpler, intervals in candidates.values():
        try:
            other = mesh_layout(simpler, size, smooth=smooth, intervals=intervals)
        except AttemptError:
            continue
        summary = mesh_quality(other.mesh).summary()
        if _mesh_rank(simpler, summary) > _mesh_rank(best[0], best[2]):
            best = (simpler, other, summary)
    chosen, mesh_result, theirs = best
    if chosen is layout:
        note = f"sliver sheets kept: {sorted(candidates)} blocks without them mesh no better"
        return replace(layout, notes=(*layout.notes, note)), result
    note = (
        f"sliver sheets collapsed, they mesh better: min scaled Jacobian "
        f"{theirs['scaled_jacobian_min']:.3f} and {theirs['scaled_jacobian_pct_above_0.95']:.1f} % "
        f"above 0.95, against {mine['scaled_jacobian_min']:.3f} and "
        f"{mine['scaled_jacobian_pct_above_0.95']:.1f} % with {len(layout.blocks)} blocks"
    )
    return replace(chosen, notes=(*chosen.notes, note)), mesh_result


#: A block at least this much longer than wide (:class:`~quadblock.layout.measures.
#: LayoutMeasures`), or round a singularity whose sectors depart from a regular mesh's angle by
#: at least :data:`PAIR_DEVIATION_DEG`, is strongly distorted: a +/- pair added in it may hold
#: its elements square (the paper's Fig. 31, after Armstrong et al. 2018).
PAIR_ASPECT_RATIO = 6.0
PAIR_DEVIATION_DEG = 30.0
#: ... unless its mesh has this share (%) of elements above scaled Jacobian 0.95 already:
#: there is little to win, and the two meshings more are not spent (the octagon, 97 %).
PAIR_WORTH_BELOW = 90.0
#: The added pair's two singularities lie this many block widths apart along its length.
PAIR_SPACING = 1.0
#: Pairs are added one at a time, each in the most distorted block of the layout before it,
#: while one is kept and the share stays under PAIR_WORTH_BELOW: at most this many (glyph B:
#: a pair in each bowl, 67.4 % -> 86.9 % -> 99.1 % above 0.95). Each after the first must also
#: keep the minimum scaled Jacobian.
PAIRS_ADDED = 3
#: Blocks tried in all: where no pair is kept in the most distorted block (none meshes, or
#: none better), the next one is tried (glyph g: the first has no interval assignment with
#: a pair, the second and third take one each, 86.2 % -> 96.3 % above 0.95).
PAIR_TRIES = 5


@dataclass(frozen=True)
class DistortedBlock:
    """The block a +/- pair may help: the curve along its middle, and why.

    Attributes
    ----------
    block : int
    middle : (k, 2) float
        Points half-way between its two long sides, from one short side to the other.
    width : float
        Its mean width across (the mean length of its short sides).
    reason : str
    """

    block: int
    middle: np.ndarray
    width: float
    reason: str

    def points_along(self, half: float):
        """The two points ``half`` either side of the middle of :attr:`middle`: ``(2, 2)``."""
        length = float(np.linalg.norm(np.diff(self.middle, axis=0), axis=1).sum())
        offsets = np.clip(np.array([-half, half]) / max(length, 1e-300), -0.5, 0.5)
        return _at_fractions(self.middle, 0.5 + offsets)


def _distorted_block(layout: BlockLayout, intervals, *, skip=frozenset()) -> DistortedBlock | None:
    """The most distorted block of ``layout`` by its measures, not one of ``skip``, or None
    when none is."""
    from quadblock.layout.measures import layout_measures

    if layout.method.endswith("+fallback") or not layout.blocks:
        return None
    measures = layout_measures(layout, intervals)
    ratios = np.array(measures.block_aspect_ratios, dtype=float)
    ratios[list(skip)] = 0.0
    b = int(np.argmax(ratios))
    reason = f"block {b} is {ratios[b]:.1f} times longer than wide"
    if ratios[b] < PAIR_ASPECT_RATIO:
        worst = max(measures.singularities, key=lambda a: a.deviation_deg, default=None)
        if worst is None or worst.deviation_deg < PAIR_DEVIATION_DEG:
            return None
        b = _block_at(layout, worst.vertex, ratios)
        if b in skip:
            return None
        reason = f"the sectors at {format_point(worst.point)} depart {worst.deviation_deg:.0f} deg"
    sides = [layout.side_points(b, k) for k in range(4)]
    lengths = [float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in sides]
    k = 0 if lengths[0] + lengths[2] >= lengths[1] + lengths[3] else 1
    fractions = np.linspace(0.0, 1.0, 33)
    middle = 0.5 * (_at_fractions(sides[k], fractions) + _at_fractions(sides[k + 2], 1 - fractions))
    width = 0.5 * (lengths[k + 1] + lengths[(k + 3) % 4])
    return DistortedBlock(b, middle, width, reason)


def _at_fractions(points, fractions):
    """Points at ``fractions`` of the arc length of a polyline ``(k, 2)``: ``(f, 2)``."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    at = np.asarray(fractions) * s[-1]
    return np.column_stack([np.interp(at, s, points[:, j]) for j in (0, 1)])


def _block_at(layout: BlockLayout, vertex: int, ratios) -> int:
    """The longest (by ``ratios``) of the blocks with a side through layout vertex ``vertex``."""
    touching = [
        b
        for b, block in enumerate(layout.blocks)
        if any(
            vertex in (layout.edges[r.edge].start, layout.edges[r.edge].end)
            for side in block.sides
            for r in side
        )
    ]
    return max(touching, key=lambda b: ratios[b], default=int(ratios.argmax()))


def _pairs_added(
    layout: BlockLayout,
    result: MeshResult,
    attempt: LayoutAttempt,
    *,
    size: float,
    smooth: str,
    progress: ProgressCallback | None,
) -> tuple[BlockLayout, MeshResult, QualityReport | None]:
    """``(layout, result, quality)`` with +/- pairs added one at a time where they help
    (:data:`PAIRS_ADDED`, :data:`PAIR_TRIES`); ``quality`` is None when no mesh was measured.
    """
    from quadblock.quality import mesh_quality

    quality, first = None, result
    skip: set[int] = set()
    added = 0
    for _ in range(PAIR_TRIES):
        target = _distorted_block(layout, result.intervals, skip=skip)
        if target is None:
            break
        # The layout says a pair may help; the mesh says whether there is anything to win.
        quality = mesh_quality(result.mesh) if quality is None else quality
        if quality.summary()["scaled_jacobian_pct_above_0.95"] >= PAIR_WORTH_BELOW:
            break
        # A pair after the first may not lower the worst element: the share it gains would
        # be paid for by it (glyph C's third pair: 63.6 -> 79.3 % above 0.95, min 0.62 -> 0.50).
        floor = quality.summary()["scaled_jacobian_min"] if result is not first else None
        with stage(progress, "meshing", "a +/- pair added"):
            before = result
            layout, result, quality = _pair_added_if_better(
                layout, result, quality, attempt, target, size=size, smooth=smooth, floor=floor
            )
        if result is before:  # no pair kept: the next most distorted block is tried
            skip.add(target.block)
            continue
        skip, added = set(), added + 1
        if added == PAIRS_ADDED:
            break
    return layout, result, quality


def _pair_added_if_better(
    layout,
    result,
    quality,
    attempt,
    target: DistortedBlock,
    *,
    size: float,
    smooth: str,
    floor: float | None = None,
):
    """``(layout, result, quality)``: as they came, or with a +/- pair added in the ``target``
    block (either way round along it: at most two more meshings), whichever meshes best by
    :func:`better_method`'s rule (:func:`_mesh_rank`) and, given a ``floor``, has a minimum
    scaled Jacobian no lower than it. The note says what was tried.
    """
    from quadblock.layout import layout_attempt
    from quadblock.meshing.intervals import assign_intervals
    from quadblock.meshing.pipeline import mesh_layout
    from quadblock.quality import mesh_quality
    from quadblock.singularity_model import Singularity

    domain = layout.domain
    used = [
        Singularity(v.point, v.index, "layout", k, ())
        for k, v in enumerate(layout.vertices)
        if v.kind == "singularity"
    ]
    ends = target.points_along(0.5 * max(PAIR_SPACING * target.width, size))
    kept = replace(attempt, cancel_within=0.0)
    mine = quality.summary()
    best = (_mesh_rank(layout, mine), layout, result, quality)
    tried = []
    for sign in (1, -1):
        plus, minus = ends if sign > 0 else ends[::-1]
        pair = [
            Singularity((float(plus[0]), float(plus[1])), 1, "pair", 0, ()),
            Singularity((float(minus[0]), float(minus[1])), -1, "pair", 1, ()),
        ]
        try:
            other, intervals = layout_attempt(
                domain, (*used, *pair), size, layout.method, kept, assign=assign_intervals
            )
            other_result = mesh_layout(other, size, smooth=smooth, intervals=intervals)
        except AttemptError as exc:
            tried.append(f"no mesh ({exc})")
            continue
        other_quality = mesh_quality(other_result.mesh)
        theirs = other_quality.summary()
        tried.append(
            f"+1 at {format_point(plus)}, -1 at {format_point(minus)}: min scaled Jacobian "
            f"{theirs['scaled_jacobian_min']:.3f} and "
            f"{theirs['scaled_jacobian_pct_above_0.95']:.1f} % above 0.95"
        )
        rank = _mesh_rank(other, theirs)
        if rank > best[0] and (floor is None or theirs["scaled_jacobian_min"] >= floor):
            best = (rank, other, other_result, other_quality)
    figures = (
        f"against {mine['scaled_jacobian_min']:.3f} and "
        f"{mine['scaled_jacobian_pct_above_0.95']:.1f} % without: " + "; ".join(tried)
    )
    _, chosen, chosen_result, chosen_quality = best
    if chosen is layout:
        note = f"a +/- pair in block {target.block} ({target.reason}) meshes no better, {figures}"
        if floor is not None:
            note += f" (a pair after the first must keep the minimum, {floor:.3f})"
    else:
        note = f"a +/- pair is added in block {target.block} ({target.reason}): {figures}"
    return replace(chosen, notes=(*layout.notes, note)), chosen_result, chosen_quality
