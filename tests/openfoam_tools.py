"""Running Debian's OpenFOAM in tests: the fixture that finds it and a runner of its tools.

``.ci/install-openfoam`` installs it; tests that need it are skipped, saying so, only when
``blockMesh`` is not installed. Debian's binaries are on PATH and only need ``WM_PROJECT_DIR``
(the folder whose ``etc/controlDict`` they read: ``/usr/share/openfoam``); sourcing its
``etc/bashrc`` works too, but prints errors about scripts Debian does not ship.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest


def _project_dir() -> str | None:
    """The OpenFOAM installation folder (the one holding ``etc/controlDict``)."""
    candidates = []
    if os.environ.get("WM_PROJECT_DIR"):
        candidates.append(os.environ["WM_PROJECT_DIR"])
    if shutil.which("dpkg"):
        listing = subprocess.run(
            ["dpkg", "-L", "openfoam"], capture_output=True, text=True, check=False
        ).stdout
        candidates += [
            str(Path(line).parent.parent)
            for line in listing.splitlines()
            if line.endswith("/etc/bashrc")
        ]
    candidates += ["/usr/share/openfoam", *sorted(glob.glob("/usr/lib/openfoam/openfoam*"))]
    for folder in candidates:
        if (Path(folder) / "etc" / "controlDict").is_file():
            return folder
    return None


def foam_environment() -> dict:
    """The environment OpenFOAM's tools run in; skips the test when they are not installed."""
    if shutil.which("blockMesh") is None or shutil.which("checkMesh") is None:
        pytest.skip("OpenFOAM's blockMesh is not installed (run .ci/install-openfoam)")
    env = {k: v for k, v in os.environ.items() if not k.startswith("FOAM_")}
    project = _project_dir()
    if project is None:
        pytest.fail("blockMesh is installed but no OpenFOAM etc/controlDict was found")
    env.setdefault("WM_PROJECT_DIR", project)
    return env


def run_foam(app: str, case: Path, env: dict) -> str:
    """Run OpenFOAM's ``app`` on ``case``; its output (also in ``case/log.app``), or fail."""
    run = subprocess.run(
        [app, "-case", str(case)],
        cwd=case,
        env={**env, "PWD": str(case)},
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    output = run.stdout + run.stderr
    (case / f"log.{app}").write_text(output)
    assert run.returncode == 0, f"{app} failed:\n{output}"
    return output


def rebuilt_by_blockmesh(case: Path, env: dict) -> tuple[Path, str]:
    """A copy of ``case`` beside it (``rebuilt``) whose polyMesh ``blockMesh`` made from the
    case's blockMeshDict; the copy and blockMesh's output."""
    rebuilt = case.parent / "rebuilt"
    shutil.copytree(case, rebuilt)
    shutil.rmtree(rebuilt / "constant" / "polyMesh")
    return rebuilt, run_foam("blockMesh", rebuilt, env)


def foam_patches(boundary_file: Path) -> dict[str, tuple[str, int]]:
    """``name -> (type, nFaces)`` from ``constant/polyMesh/boundary``."""
    text = boundary_file.read_text()
    found = re.findall(r"(\w+)\s*\{\s*type\s+(\w+);[^}]*?nFaces\s+(\d+);", text)
    return {name: (kind, int(n)) for name, kind, n in found}
