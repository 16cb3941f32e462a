"""Each Gmsh mesh in a child process with a fresh Gmsh session (see :mod:`quadblock.compare`
for why): the request goes in on stdin as JSON, the arrays come back in an ``.npz`` file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from quadblock.compare.occ import gmsh_mesh, import_peer_gmsh
from quadblock.compare.records import GMSH_TIMEOUT, PEERS, PeerMesh
from quadblock.errors import OptionError, QuadblockError
from quadblock.geometry.domain import Domain


class GmshError(QuadblockError):
    """A Gmsh run that gave no mesh: Gmsh failed, crashed or timed out (the message says
    which; :func:`compare` puts it in the row)."""


def _domain_data(domain: Domain) -> dict:
    return {
        "outer": {"curves": [c.to_dict() for c in domain.outer.curves]},
        "holes": [{"curves": [c.to_dict() for c in h.curves]} for h in domain.holes],
    }


def run_gmsh(domain: Domain, method: str, size: float, timeout: float = GMSH_TIMEOUT) -> PeerMesh:
    """One Gmsh mesh of ``domain`` by peer ``method`` at ``Mesh.MeshSizeMax = size``, made in a
    child process with a fresh Gmsh session (see the module docstring for why).

    Parameters
    ----------
    domain : Domain
    method : str
        One of :data:`PEERS`.
    size : float
        ``Mesh.MeshSizeMax``.
    timeout : float
        Seconds the child may take.

    Returns
    -------
    PeerMesh

    Raises
    ------
    MissingDependencyError
        gmsh is not installed.
    GmshError
        Gmsh failed, crashed or timed out; the message says which.
    """
    if method not in PEERS:
        raise OptionError(f"unknown peer {method!r} (choose from: {', '.join(PEERS)})")
    import_peer_gmsh()
    package_root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="quadblock-gmsh-") as tmp:
        out = Path(tmp) / "mesh.npz"
        request = {"domain": _domain_data(domain), "method": method, "size": size, "out": str(out)}
        try:
            done = subprocess.run(
                [sys.executable, "-c", "from quadblock.compare.runner import child; child()"],
                input=json.dumps(request),
                capture_output=True,
                text=True,
                env=env,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired as exc:
            raise GmshError(f"gmsh took more than {timeout:g} s") from exc
        if done.returncode < 0:
            raise GmshError(f"gmsh crashed (signal {-done.returncode})")
        if done.returncode != 0 or not out.exists():
            lines = done.stderr.strip().splitlines()
            raise GmshError(lines[-1] if lines else f"exit status {done.returncode}")
        with np.load(out) as data:
            return PeerMesh(
                data["points"],
                data["quads"],
                data["triangles"],
                float(data["seconds"]),
                size,
            )


def child() -> None:
    """Entry point of the child process of :func:`run_gmsh`: request on stdin, arrays out."""
    from quadblock.readers.json_format import domains_from_dict

    request = json.loads(sys.stdin.read())
    try:
        (domain,) = domains_from_dict(request["domain"])
        peer = gmsh_mesh(domain, request["method"], float(request["size"]))
    except Exception as exc:
        sys.stderr.write(f"gmsh: {one_line(exc)}\n")
        sys.exit(3)
    np.savez(
        request["out"],
        points=peer.points,
        quads=peer.quads,
        triangles=peer.triangles,
        seconds=peer.seconds,
    )


def one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    text = lines[0] if lines else ""
    if isinstance(exc, QuadblockError) or not text:
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}"
