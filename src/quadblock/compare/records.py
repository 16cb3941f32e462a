"""The records of a comparison: a Gmsh mesh (:class:`PeerMesh`), a row (:class:`MethodResult`)
and the table (:class:`Comparison`), with the names of the rows and the count tolerance."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quadblock.geometry.domain import Domain
from quadblock.quality import GOOD_SCALED_JACOBIAN, POOR_SCALED_JACOBIAN, QualityReport
from quadblock.results import MeshedDomain

#: The rows of a comparison, in table order.
METHODS = ("ma", "offset", "gmsh-paving", "gmsh-quasi-structured")
#: The Gmsh rows.
PEERS = ("gmsh-paving", "gmsh-quasi-structured")
#: How each row is named in tables and pictures.
LABELS = {
    "ma": "MA (this work)",
    "offset": "offset (this work)",
    "gmsh-paving": "Gmsh Frontal-Delaunay + Blossom",
    "gmsh-quasi-structured": "Gmsh quasi-structured",
}
#: A peer's element count may differ from the MA mesh's by this fraction.
COUNT_TOLERANCE = 0.02
#: Most meshes made per peer to match the element count.
MAX_TRIES = 10
#: Seconds one Gmsh mesh may take before its row fails.
GMSH_TIMEOUT = 600.0
#: What to install for the Gmsh rows.
PEERS_HINT = "pip install 'quadblock[peers]'"


@dataclass(frozen=True, eq=False)
class PeerMesh:
    """One mesh made by Gmsh, as plain arrays.

    Attributes
    ----------
    points : (n, 2) float
    quads : (m, 4) int
        Counter-clockwise (the whole mesh is turned so; a single clockwise quad stays so).
    triangles : (t, 3) int
        Triangles the recombination left.
    seconds : float
        Geometry, ``generate(2)`` and reading the mesh back.
    size : float
        The ``Mesh.MeshSizeMax`` it was made with.
    """

    points: np.ndarray
    quads: np.ndarray
    triangles: np.ndarray
    seconds: float
    size: float

    def __post_init__(self):
        for name, dtype, width in (
            ("points", np.float64, 2),
            ("quads", np.int64, 4),
            ("triangles", np.int64, 3),
        ):
            arr = np.array(getattr(self, name), dtype=dtype).reshape(-1, width)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def elements(self) -> int:
        return len(self.quads) + len(self.triangles)


@dataclass(frozen=True, eq=False)
class MethodResult:
    """One row of a comparison: a mesher's mesh, its quality, its time, or why there is none.

    Attributes
    ----------
    method : str
        One of :data:`METHODS`.
    status : str
        ``"ok"``, ``"unavailable: <reason>"`` or ``"failed: <reason>"``.
    points : (n, 2) float
    quads : (m, 4) int
    triangles : (t, 3) int
        Empty unless a peer left triangles.
    quality : QualityReport or None
        ``quad_quality(points, quads)``; None when there is no mesh.
    seconds : float or None
        Wall time of the mesh reported.
    seconds_total : float or None
        Wall time of every try (the same as ``seconds`` for ours).
    size : float or None
        The size it was meshed with: h for ours, ``Mesh.MeshSizeMax`` for Gmsh.
    tries : int
        Meshes made (1 for ours).
    notes : tuple of str
    meshed : MeshedDomain or None
        Our pipeline's whole result (block layout and all), for pictures.
    """

    method: str
    status: str
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    quads: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.int64))
    quality: QualityReport | None = None
    seconds: float | None = None
    seconds_total: float | None = None
    size: float | None = None
    tries: int = 0
    notes: tuple[str, ...] = ()
    meshed: MeshedDomain | None = field(default=None, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def label(self) -> str:
        return LABELS.get(self.method, self.method)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def elements(self) -> int:
        """Quads plus triangles."""
        return len(self.quads) + len(self.triangles)

    def row(self, reference: int | None = None) -> dict:
        """The row of the table as plain JSON values (None where there is no mesh).

        Parameters
        ----------
        reference : int, optional
            The MA mesh's element count, for ``elements_vs_ma_pct``.
        """
        row: dict[str, object] = {
            "method": self.method,
            "label": self.label,
            "status": self.status,
            "elements": None,
            "quads": None,
            "triangles": None,
            "nodes": None,
            "elements_vs_ma_pct": None,
        }
        measures: dict[str, object] = dict.fromkeys(_MEASURES)
        if self.ok and self.quality is not None:
            s = self.quality.summary()
            row.update(
                elements=self.elements,
                quads=len(self.quads),
                triangles=len(self.triangles),
                nodes=len(self.points),
            )
            if reference:
                row["elements_vs_ma_pct"] = 100.0 * (self.elements - reference) / reference
            measures = {key: s[key] for key in _MEASURES if key in s}
            valence = self.quality.valence_histogram
            measures["irregular_nodes"] = int(sum(c for v, c in valence.items() if v != 4))
            measures["valence"] = {str(v): c for v, c in valence.items()}
        row.update(measures)
        row.update(
            seconds=self.seconds,
            seconds_total=self.seconds_total,
            size=self.size,
            tries=self.tries,
            notes=list(self.notes),
        )
        return row


#: The measures of the paper's Figs 24-26 in a row, in order (keys of QualityReport.summary).
_MEASURES = (
    f"scaled_jacobian_pct_above_{GOOD_SCALED_JACOBIAN}",
    f"scaled_jacobian_pct_below_{POOR_SCALED_JACOBIAN}",
    "scaled_jacobian_min",
    "scaled_jacobian_avg",
    "min_angle_min",
    "min_angle_avg",
    "aspect_ratio_avg",
    "aspect_ratio_max",
    "inverted",
    "irregular_nodes",
    "valence",
)


@dataclass(frozen=True, eq=False)
class Comparison:
    """The rows of one comparison, in :data:`METHODS` order.

    Attributes
    ----------
    domain : Domain
    size : float
        The target element size h of our methods.
    results : tuple of MethodResult
    machine : dict
        Where it ran (:func:`machine_info`).
    source : str
        The file the domain came from, if any.
    """

    domain: Domain
    size: float
    results: tuple[MethodResult, ...]
    machine: dict
    source: str = ""

    def result(self, method: str) -> MethodResult:
        """The row of ``method``."""
        for r in self.results:
            if r.method == method:
                return r
        raise KeyError(method)

    @property
    def reference(self) -> int | None:
        """The MA mesh's element count, or None when it failed."""
        ma = self.result("ma")
        return ma.elements if ma.ok else None

    def table(self) -> list[dict]:
        """One :meth:`MethodResult.row` per method."""
        return [r.row(self.reference) for r in self.results]

    def to_dict(self) -> dict:
        """Everything ``compare.json`` holds."""
        return {
            "domain": self.domain.name,
            "source": self.source,
            "size": self.size,
            "count_tolerance_pct": 100.0 * COUNT_TOLERANCE,
            "machine": dict(self.machine),
            "rows": self.table(),
        }
