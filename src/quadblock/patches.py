"""Boundary patches: their names and their types (wall, inlet, ...), as solvers need them.

A patch is a set of boundary curves that share a name: the name the input gives a curve (a DXF
layer, an SVG id, a JSON ``name``), else its loop's (``outer``, ``hole1``, ``hole2``, ...).
Every patch has a :class:`PatchType`. By convention, as CFD tools name them:

* a patch whose name starts with ``inlet``/``inflow`` is an inlet, ``outlet``/``outflow`` an
  outlet, ``wall`` a wall, ``symmetry`` (or the word ``sym``: ``sym``, ``sym_top``, not
  ``symbol``) a symmetry plane (case-insensitive);
* else a patch on a hole (an obstacle: a cylinder, an airfoil) is a wall;
* else (the outer boundary, a far field) it is a plain patch.

``--patch-type NAME=TYPE`` (``patch_types={NAME: TYPE}`` in the API) sets any patch's type.
The writers carry the type: blockMeshDict and the polyMesh ``boundary`` (``wall``, ``patch``,
``symmetryPlane``; inlets and outlets are ``patch`` in the groups ``inlet``/``outlet``), the
CGNS families' ``FamilyBC`` (``BCWall``, ``BCInflow``, ``BCOutflow``, ``BCSymmetryPlane``), one
more physical group per type in ``.msh``, and Abaqus node and face sets per type.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Mapping

import numpy as np

from quadblock.errors import OptionError


class PatchType(enum.StrEnum):
    """What a boundary patch is to a solver."""

    WALL = "wall"
    PATCH = "patch"
    SYMMETRY_PLANE = "symmetryPlane"
    INLET = "inlet"
    OUTLET = "outlet"


#: Name prefixes (lower case) that give a patch its type by convention, tried in this order.
NAME_CONVENTIONS: tuple[tuple[tuple[str, ...], PatchType], ...] = (
    (("inlet", "inflow"), PatchType.INLET),
    (("outlet", "outflow"), PatchType.OUTLET),
    (("wall",), PatchType.WALL),
    (("symmetry",), PatchType.SYMMETRY_PLANE),
)

#: Short prefixes that say a type only as a word of their own (``sym``, ``sym_top``, ``sym2``;
#: not ``symbol_cutout``).
SHORT_CONVENTIONS: tuple[tuple[str, PatchType], ...] = (("sym", PatchType.SYMMETRY_PLANE),)

#: Prefix of the patch names of region k in a mesh of several regions (``region2_hole1``).
REGION_PREFIX = "region"


def loop_patch_name(loop: int, curve_name: str | None) -> str:
    """The patch of a curve: its own name, else its loop's (``outer``, ``hole<k>``)."""
    if curve_name is not None:
        return curve_name
    return "outer" if loop == 0 else f"hole{loop}"


def edge_patch_name(domain, edge) -> str:
    """The patch of a boundary layout edge: ``edge.patch`` (the name all its curves share),
    else the patch of the curve it starts on."""
    if edge.patch is not None:
        return edge.patch
    piece = edge.boundary[0]
    return loop_patch_name(piece.loop, domain.loops[piece.loop].names[piece.curve])


def domain_patch_names(domain) -> tuple[str, ...]:
    """Every patch name ``domain``'s curves give, in loop and curve order, each once."""
    return tuple(domain_patch_types(domain))


def domain_patch_types(domain) -> dict[str, PatchType]:
    """``{patch name: type by convention}`` of ``domain``'s patches, in loop and curve order
    (a name on a hole and on the outer loop alike counts as on a hole, as the mesh counts it)."""
    on_hole: dict[str, bool] = {}
    for k, loop in enumerate(domain.loops):
        for curve_name in loop.names:
            name = loop_patch_name(k, curve_name)
            on_hole[name] = on_hole.get(name, False) or k > 0
    return {name: conventional_type(name, on_hole=hole) for name, hole in on_hole.items()}


def parse_patch_type(text: str, *, name: str = "patch type") -> PatchType:
    """``"wall"`` (any case of a type's name) as a :class:`PatchType`; OptionError otherwise,
    naming the option ``name``."""
    for kind in PatchType:
        if text.lower() == kind.value.lower():
            return kind
    choices = ", ".join(kind.value for kind in PatchType)
    raise OptionError(f"{name} must be one of {choices}, not {text!r}")


def check_patch_types(patch_types: Mapping[str, str] | None) -> dict[str, PatchType]:
    """The ``patch_types`` option as names to types, refused (OptionError) if malformed."""
    if patch_types is None:
        return {}
    if not isinstance(patch_types, Mapping):
        raise OptionError(
            f"patch_types must be a mapping of patch name to type, not {patch_types!r}"
        )
    checked = {}
    for name, kind in patch_types.items():
        if not isinstance(name, str) or not name:
            raise OptionError(f"patch_types: a patch name must be a non-empty string, not {name!r}")
        checked[name] = parse_patch_type(str(kind), name=f"patch_types[{name!r}]")
    return checked


def check_patch_names(requested: Iterable[str], known: Iterable[str], *, where: str) -> None:
    """Refuse (OptionError) a requested patch name that ``where`` does not have."""
    known = tuple(known)
    unknown = [name for name in requested if name not in known]
    if unknown:
        raise OptionError(
            f"patch_types: {where} has no patch {unknown[0]!r} (its patches: {', '.join(known)})"
        )


def conventional_type(name: str, *, on_hole: bool) -> PatchType:
    """The type a patch gets by convention (module docstring)."""
    lower = name.lower()
    for prefixes, kind in NAME_CONVENTIONS:
        if lower.startswith(prefixes):
            return kind
    for prefix, kind in SHORT_CONVENTIONS:
        rest = lower[len(prefix) :]
        if lower.startswith(prefix) and not rest[:1].isalpha():
            return kind
    return PatchType.WALL if on_hole else PatchType.PATCH


def _base_name(name: str) -> str:
    """``hole1`` of ``region2_hole1``; a name without a region prefix as it is."""
    head, sep, rest = name.partition("_")
    if sep and head.startswith(REGION_PREFIX) and head[len(REGION_PREFIX) :].isdigit():
        return rest
    return name


def _patches_on_holes(mesh) -> np.ndarray:
    """For each patch of a one-region ``mesh``, whether its edges lie on a hole (loop > 0).

    A mesh of several regions (:func:`~quadblock.regions.combined_mesh`) has its types set
    region by region before the loops are numbered on, so it never gets here.
    """
    on_hole = np.zeros(len(mesh.patch_names), bool)
    if mesh.node_curve is None or not len(mesh.boundary_edges):
        return on_hole
    loops = mesh.node_curve[mesh.boundary_edges[:, 0], 0]
    on_hole[mesh.boundary_patches[loops > 0]] = True
    return on_hole


def patch_types_of(mesh) -> tuple[PatchType, ...]:
    """The type of each of ``mesh.patch_names``: ``mesh.patch_types`` where set, else by
    convention."""
    if mesh.patch_types:
        return tuple(PatchType(kind) for kind in mesh.patch_types)
    on_hole = _patches_on_holes(mesh)
    return tuple(
        conventional_type(_base_name(name), on_hole=bool(hole))
        for name, hole in zip(mesh.patch_names, on_hole, strict=True)
    )


def with_patch_types(mesh, patch_types: Mapping[str, PatchType]):
    """``mesh`` with its patch types resolved: the conventional ones, then ``patch_types``
    by name (a name without a region prefix sets that patch in every region)."""
    from dataclasses import replace

    kinds = list(patch_types_of(mesh))
    for k, name in enumerate(mesh.patch_names):
        for key in (name, _base_name(name)):
            if key in patch_types:
                kinds[k] = PatchType(patch_types[key])
                break
    return replace(mesh, patch_types=tuple(str(kind) for kind in kinds))


def patch_type_table(mesh) -> dict[str, str]:
    """``{patch name: type}`` of ``mesh``, as the report gives it."""
    return {
        name: str(kind) for name, kind in zip(mesh.patch_names, patch_types_of(mesh), strict=True)
    }


def layout_patch_types(layout, patch_types: Mapping[str, str] | None = None) -> dict[str, str]:
    """``{patch name: type}`` of a layout's patches (its domain's, :func:`domain_patch_types`),
    with ``patch_types`` (as a mesh's :func:`patch_type_table` gives them) over the convention."""
    given = dict(patch_types or {})
    return {
        name: str(given.get(name) or kind)
        for name, kind in domain_patch_types(layout.domain).items()
    }


def foam_patch_type(kind: str) -> tuple[str, tuple[str, ...]]:
    """OpenFOAM's ``type`` and ``inGroups`` of a patch type: inlets and outlets are plain
    patches in the group of their name, as OpenFOAM's tutorials and snappyHexMesh make them."""
    kind = PatchType(kind)
    if kind in (PatchType.INLET, PatchType.OUTLET):
        return "patch", (str(kind),)
    if kind is PatchType.WALL:
        return "wall", ("wall",)
    return str(kind), ()
