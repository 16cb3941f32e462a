"""Outputs are all written or none: checked before any work, staged, verified, renamed together.

Failures are made without a full disk: ``os.write`` or a writer monkeypatched to raise
``ENOSPC``, a directory in the way, a read-only folder (skipped as root, where chmod does not
stop writes), a SIGTERM sent from inside a writer.
"""

from __future__ import annotations

import errno
import importlib
import json
import os
import signal
import sys
import warnings

import numpy as np
import pytest

from quadblock.cli.main import main
from quadblock.errors import InputError, InternalError, OutputError
from quadblock.writers import atomic_path
from quadblock.writers.registry import write_mesh
from quadblock.writers.transaction import check_targets, transaction, write_text
from writer_meshes import rectangle_2x1_case

RECTANGLE = {
    "format": "quadblock-domain",
    "version": 1,
    "domains": [
        {
            "outer": {
                "curves": [
                    {"type": "line", "points": [[0, 0], [2, 0]], "name": "wall"},
                    {"type": "line", "points": [[2, 0], [2, 1]], "name": "outlet"},
                    {"type": "line", "points": [[2, 1], [0, 1]], "name": "wall"},
                    {"type": "line", "points": [[0, 1], [0, 0]], "name": 'in "let"'},
                ]
            },
            "holes": [],
        }
    ],
}


@pytest.fixture
def source(tmp_path):
    path = tmp_path / "rect.json"
    path.write_text(json.dumps(RECTANGLE))
    return path


def _mesh(source, *options):
    return main(["mesh", str(source), "--size", "0.5", *options])


def _files(folder) -> set[str]:
    """Every file and folder under ``folder``, hidden ones included, relative."""
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def _no_work(monkeypatch):
    """Meshing fails the test: the error must come before any work."""
    import quadblock.pipeline

    def refuse(*args, **kwargs):
        raise AssertionError("meshing started")

    monkeypatch.setattr(quadblock.pipeline, "mesh", refuse)


def _disk_full_in(monkeypatch, module, function):
    """``module.function`` raises ENOSPC, as a writer on a full disk would."""

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(module, function, full)


# -- all or nothing ----------------------------------------------------------------------------


def test_every_output_of_a_run_is_written(source, tmp_path):
    outputs = ["m.msh", "m.vtu", "m.vtm", "case/system/blockMeshDict", "m.inp", "m.p3d"]
    options = [f for out in outputs for f in ("-o", str(tmp_path / out))]
    assert _mesh(source, *options, "--report", str(tmp_path / "r.json")) == 0
    assert _files(tmp_path) == {
        "rect.json",
        "m.msh",
        "m.vtu",
        "m.vtm",
        "m",
        "m/m_0.vts",
        *(f"m/m_{k}.vtu" for k in (1, 2, 3)),
        "case",
        "case/system",
        "case/system/blockMeshDict",
        "m.inp",
        "m.p3d",
        "m.p3d.patches.json",
        "r.json",
    }


def test_a_failing_later_output_leaves_no_earlier_one(source, tmp_path, monkeypatch, capsys):
    import quadblock.writers.vtk as vtk_writer

    _disk_full_in(monkeypatch, vtk_writer, "write_text")
    outputs = ["m.inp", "case/system/blockMeshDict", "m.vtu"]
    options = [f for out in outputs for f in ("-o", str(tmp_path / out))]
    assert _mesh(source, *options, "--report", str(tmp_path / "r.json")) == 2
    assert _files(tmp_path) == {"rect.json"}  # case/system made for the run went too
    err = capsys.readouterr().err
    assert err == f"error: {tmp_path / 'm.vtu'}: cannot write it: No space left on device\n"


def test_a_full_disk_under_os_write_is_exit_2_naming_the_users_path(
    source, tmp_path, monkeypatch, capsys
):
    _disk_full_in(monkeypatch, os, "write")
    assert _mesh(source, "-o", str(tmp_path / "m.msh")) == 2
    assert _files(tmp_path) == {"rect.json"}
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"error: {tmp_path / 'm.msh'}: cannot write it" in err


def test_short_writes_are_completed():
    real = os.write

    def short(fd, data):
        return real(fd, bytes(data[:7]))

    with pytest.MonkeyPatch.context() as m:
        m.setattr(os, "write", short)
        import tempfile

        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "a.txt")
            write_text(path, "x" * 100)
            assert open(path).read() == "x" * 100


def test_a_write_that_makes_no_progress_is_a_full_disk(tmp_path, monkeypatch):
    monkeypatch.setattr(os, "write", lambda fd, data: 0)
    with pytest.raises(OutputError, match=r"m\.inp: cannot write it: No space left on device"):
        write_mesh(tmp_path / "m.inp", rectangle_2x1_case().mesh)
    assert _files(tmp_path) == set()


def test_sigterm_while_writing_removes_every_temporary_file(source, tmp_path, monkeypatch):
    import quadblock.writers.vtk as vtk_writer

    def killed(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(vtk_writer, "write_text", killed)
    previous = signal.getsignal(signal.SIGTERM)
    status = _mesh(source, "-o", str(tmp_path / "m.inp"), "-o", str(tmp_path / "m.vtu"))
    assert status == 130
    assert _files(tmp_path) == {"rect.json"}
    assert signal.getsignal(signal.SIGTERM) is previous


def test_ctrl_c_while_writing_removes_every_temporary_file(source, tmp_path, monkeypatch):
    import quadblock.writers.gmsh_msh as msh_writer

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(msh_writer, "write_text", interrupted)
    assert _mesh(source, "-o", str(tmp_path / "m.inp"), "-o", str(tmp_path / "m.msh")) == 130
    assert _files(tmp_path) == {"rect.json"}


def test_a_failed_run_keeps_the_previous_outputs(source, tmp_path, monkeypatch):
    assert _mesh(source, "-o", str(tmp_path / "m.inp"), "-o", str(tmp_path / "m.vtm")) == 0
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    import quadblock.writers.vtk as vtk_writer

    _disk_full_in(monkeypatch, vtk_writer, "vtm_text")
    assert main(["mesh", str(source), "--size", "0.3", "-o", str(tmp_path / "m.inp"),
                 "-o", str(tmp_path / "m.vtm")]) == 2  # fmt: skip
    after = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before


# -- checked before any work -------------------------------------------------------------------


@pytest.mark.parametrize("option", ["--report", "-o", "--plot"])
def test_an_output_equal_to_the_input_is_refused(option, source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    before = source.read_bytes()
    args = [option, str(source)]
    if option == "-o":
        (tmp_path / "m.inp").symlink_to(source)
        args = [option, str(tmp_path / "m.inp")]
    if option == "--plot":
        os.link(source, tmp_path / "rect.png")  # the same file under another name
        args = [option, str(tmp_path / "rect.png")]
    assert _mesh(source, *args) == 2
    assert source.read_bytes() == before
    assert "is an input of this run" in capsys.readouterr().err


def test_a_bad_picture_extension_is_refused_before_any_work(source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    assert _mesh(source, "-o", str(tmp_path / "m.inp"), "--plot", str(tmp_path / "m.xyz")) == 2
    assert "--plot" in capsys.readouterr().err
    assert _files(tmp_path) == {"rect.json"}


def test_a_directory_in_the_way_is_refused_before_any_work(source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    (tmp_path / "m.vtu").mkdir()
    assert _mesh(source, "-o", str(tmp_path / "m.inp"), "-o", str(tmp_path / "m.vtu")) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'm.vtu'}: is a directory\n"


def test_a_file_in_the_way_of_a_folder_is_refused(source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    (tmp_path / "case").write_text("")
    assert _mesh(source, "-o", str(tmp_path / "case" / "system" / "blockMeshDict")) == 2
    assert "case is a file, not a folder" in capsys.readouterr().err
    (tmp_path / "m").write_text("")
    assert _mesh(source, "-o", str(tmp_path / "m.vtm")) == 2  # its pieces go in m/
    assert "a file is in the way" in capsys.readouterr().err


def test_nothing_may_lie_in_a_folder_that_an_output_replaces(source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    (tmp_path / "m").mkdir()
    assert _mesh(source, "-o", str(tmp_path / "m.vtm"), "--report", str(tmp_path / "m/r.json")) == 2
    assert "which an output replaces whole" in capsys.readouterr().err
    inner = tmp_path / "case" / "rect.json"
    inner.parent.mkdir()
    inner.write_text(source.read_text())
    assert _mesh(inner, "-o", str(tmp_path / "case.vtm")) == 2
    assert inner.exists()


def test_the_same_output_twice_is_refused(source, tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    out = str(tmp_path / "m.png")
    assert _mesh(source, "--plot", out, "--histograms", out) == 2
    assert "written twice" in capsys.readouterr().err


def _read_only_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    probe = folder / "probe"
    try:
        probe.write_text("")
    except OSError:
        return folder
    probe.unlink()
    folder.chmod(0o700)
    pytest.skip("chmod does not stop writes here (running as root)")


def test_a_read_only_folder_is_refused_before_any_work(source, tmp_path, monkeypatch, capsys):
    folder = _read_only_folder(tmp_path)
    try:
        _no_work(monkeypatch)
        assert _mesh(source, "-o", str(folder / "m.inp")) == 2
        err = capsys.readouterr().err
        assert err == f"error: {folder / 'm.inp'}: cannot write it: Permission denied\n"
    finally:
        folder.chmod(0o700)


def test_check_targets_names_a_folder_it_cannot_make(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match=r"file/a/m\.vtu: cannot write it: .*not a folder"):
        check_targets([tmp_path / "file" / "a" / "m.vtu"])
    check_targets([tmp_path / "new" / "deeper" / "m.vtu"])
    assert _files(tmp_path) == {"file"}


def test_a_missing_optional_package_is_exit_2_before_any_work(
    source, tmp_path, monkeypatch, capsys
):
    monkeypatch.setitem(sys.modules, "CGNS.MAP", None)
    _no_work(monkeypatch)
    assert _mesh(source, "-o", str(tmp_path / "m.inp"), "-o", str(tmp_path / "m.cgns")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "pip install 'quadblock[cgns]'" in err
    assert _files(tmp_path) == {"rect.json"}


# -- modes, names, warnings --------------------------------------------------------------------


def test_an_existing_files_mode_is_kept(tmp_path):
    path = tmp_path / "m.inp"
    path.write_text("old")
    path.chmod(0o600)
    write_mesh(path, rectangle_2x1_case().mesh)
    assert path.read_text().startswith("*HEADING")
    assert path.stat().st_mode & 0o777 == 0o600


def test_a_new_file_gets_the_mode_open_would_give(tmp_path):
    umask = os.umask(0o022)
    try:
        write_mesh(tmp_path / "m.inp", rectangle_2x1_case().mesh)
        write_mesh(tmp_path / "m.vtm", rectangle_2x1_case().mesh)
    finally:
        os.umask(umask)
    assert (tmp_path / "m.inp").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "m").stat().st_mode & 0o777 == 0o755
    assert {p.stat().st_mode & 0o777 for p in (tmp_path / "m").iterdir()} == {0o644}


def test_the_report_maps_patch_names_to_the_names_written(source, tmp_path):
    report = tmp_path / "r.json"
    outs = ["m.msh", "m.inp", "m.vtu", "blockMeshDict"]
    options = [f for out in outs for f in ("-o", str(tmp_path / out))]
    assert _mesh(source, *options, "--report", str(report)) == 0
    outputs = json.loads(report.read_text())["outputs"]
    foam = outputs[str(tmp_path / "blockMeshDict")]["patch_names"]['in "let"']
    assert f"\n    {foam}\n    {{\n        type patch;" in (tmp_path / "blockMeshDict").read_text()
    assert outputs[str(tmp_path / "m.msh")]["patch_names"]['in "let"'] == "in _let_"
    assert outputs[str(tmp_path / "m.inp")]["patch_names"]['in "let"'] == "in__let_"
    assert outputs[str(tmp_path / "m.vtu")]["patch_names"]['in "let"'] == 'in "let"'
    assert outputs[str(tmp_path / "m.inp")]["format"] == "abaqus"


def test_numpy_warnings_while_writing_become_warning_lines(source, tmp_path, monkeypatch, capsys):
    import quadblock.writers.abaqus as abaqus

    real = abaqus.abaqus_text

    def noisy(mesh, *args, **kwargs):
        with np.errstate(divide="warn"):
            np.float64(1.0) / np.float64(0.0)
        return real(mesh, *args, **kwargs)

    monkeypatch.setattr(abaqus, "abaqus_text", noisy)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        assert _mesh(source, "-o", str(tmp_path / "m.inp")) == 0
    err = capsys.readouterr().err
    assert err == "warning: RuntimeWarning: divide by zero encountered in scalar divide\n"


# -- the transaction itself --------------------------------------------------------------------


def test_nothing_appears_until_the_transaction_ends(tmp_path):
    with transaction():
        for name in ("a.txt", "b.txt"):
            with atomic_path(tmp_path / name) as tmp:
                write_text(tmp, name)
        assert not (tmp_path / "a.txt").exists()
    assert (tmp_path / "a.txt").read_text() == "a.txt"
    assert _files(tmp_path) == {"a.txt", "b.txt"}


def test_only_what_was_written_is_synced_not_the_users_other_files(tmp_path, monkeypatch):
    # The folder an output goes into may be /tmp or a home folder: syncing everything under it
    # once took 52 s of a 1 s run.
    for k in range(30):
        (tmp_path / "theirs" / str(k)).mkdir(parents=True)
        (tmp_path / "theirs" / str(k) / "data.bin").write_bytes(b"x")
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: synced.append(fd) or real(fd))
    with transaction():
        with atomic_path(tmp_path / "mesh.txt") as tmp:
            write_text(tmp, "mesh")
    assert (tmp_path / "mesh.txt").read_text() == "mesh"
    assert len(synced) <= 3  # the file, its temporary's folder, the target folder's entries


def test_an_error_in_the_transaction_removes_every_file(tmp_path):
    with pytest.raises(RuntimeError), transaction():
        with atomic_path(tmp_path / "sub" / "a.txt") as tmp:
            write_text(tmp, "a")
        raise RuntimeError("later failure")
    assert _files(tmp_path) == set()


def test_an_empty_output_is_an_error(tmp_path):
    with pytest.raises(OutputError, match=r"a\.txt: cannot write it: the writer wrote nothing"):
        with atomic_path(tmp_path / "a.txt"):
            pass
    assert _files(tmp_path) == set()


def test_a_truncated_png_is_caught(tmp_path):
    with pytest.raises(OutputError, match="PNG"), atomic_path(tmp_path / "p.png") as tmp:
        write_text(tmp, "\x89PNG\r\n\x1a\n" + "x" * 100)
    assert _files(tmp_path) == set()


def test_transactions_do_not_nest():
    with pytest.raises(InternalError), transaction(), transaction():
        pass


def test_output_errors_are_input_errors_and_os_errors(tmp_path):
    (tmp_path / "m.inp").mkdir()
    with pytest.raises(OutputError) as info:
        write_mesh(tmp_path / "m.inp", rectangle_2x1_case().mesh)
    assert isinstance(info.value, InputError)
    assert isinstance(info.value, OSError)
    assert str(info.value) == f"{tmp_path / 'm.inp'}: is a directory"


# -- CGNS on a full disk -----------------------------------------------------------------------


def test_cgns_refuses_to_start_on_a_disk_without_room(tmp_path, monkeypatch):
    pytest.importorskip("CGNS.MAP")
    from types import SimpleNamespace

    monkeypatch.setattr(os, "statvfs", lambda p: SimpleNamespace(f_bavail=1, f_frsize=4096))
    with pytest.raises(OutputError, match=r"m\.cgns: cannot write it: No space left on device"):
        write_mesh(tmp_path / "m.cgns", rectangle_2x1_case().mesh)
    assert _files(tmp_path) == set()


def test_cgns_that_does_not_read_back_is_refused(tmp_path, monkeypatch):
    cgns_map = pytest.importorskip("CGNS.MAP")

    def truncated(path, tree, *args, **kwargs):
        open(path, "wb").write(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)

    monkeypatch.setattr(cgns_map, "save", truncated)
    with pytest.raises(OutputError, match=r"m\.cgns: cannot write it: the file does not read"):
        write_mesh(tmp_path / "m.cgns", rectangle_2x1_case().mesh)
    assert _files(tmp_path) == set()


def test_a_read_only_file_system_is_exit_2_naming_the_users_path(
    source, tmp_path, monkeypatch, capsys
):
    import tempfile

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    _no_work(monkeypatch)
    monkeypatch.setattr(tempfile, "mkdtemp", read_only)
    assert _mesh(source, "-o", str(tmp_path / "m.inp")) == 2
    err = capsys.readouterr().err
    assert err == f"error: {tmp_path / 'm.inp'}: cannot write it: Read-only file system\n"


# -- a light install: no vtk, no gmsh -----------------------------------------------------------


@pytest.mark.parametrize("module", ["vtk", "vtkmodules", "gmsh"])
def test_vtk_msh_and_inp_are_written_without_vtk_or_gmsh(module, tmp_path, monkeypatch):
    meshio = pytest.importorskip("meshio")
    for name in [m for m in sys.modules if m == module or m.startswith(f"{module}.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # import vtk / gmsh now fails
    mesh = rectangle_2x1_case().mesh
    for name in ("m.vtu", "m.vtm", "m.msh", "m.inp"):
        write_mesh(tmp_path / name, mesh)
    for name in ("m.vtu", "m.msh", "m.inp"):
        got = meshio.read(tmp_path / name)
        assert sum(len(c.data) for c in got.cells if c.type == "quad") == mesh.n_quads
    assert len(list((tmp_path / "m").glob("*.vts"))) == mesh.n_blocks


def test_the_mesh_command_writes_every_core_format_without_vtk_or_gmsh(
    source, tmp_path, monkeypatch
):
    for module in ("vtk", "vtkmodules", "gmsh", "CGNS"):
        for name in [m for m in sys.modules if m == module or m.startswith(f"{module}.")]:
            monkeypatch.delitem(sys.modules, name)
        monkeypatch.setitem(sys.modules, module, None)
    outputs = ["m.vtu", "m.vtm", "m.msh", "m.inp", "m.p3d", "blockMeshDict"]
    options = [f for out in outputs for f in ("-o", str(tmp_path / out))]
    assert _mesh(source, *options) == 0
    assert all((tmp_path / out).is_file() for out in outputs)


def test_the_all_extra_installs_every_optional_part():
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    extras = project["project"]["optional-dependencies"]
    (everything,) = extras["all"]
    named = everything.removeprefix("quadblock[").removesuffix("]").split(",")
    assert set(named) == set(extras) - {"all", "test"}


# -- blockMeshDict -----------------------------------------------------------------------------


def test_interval_counts_that_disagree_are_an_internal_error():
    from dataclasses import replace

    from quadblock.writers.openfoam import intervals_from_mesh
    from writer_meshes import square_2x2_case

    case = square_2x2_case(n=3)
    grids = list(case.mesh.block_nodes)
    grids[0] = grids[0][:, :-1]  # block 0 now has one interval fewer along its bottom edge
    with pytest.raises(InternalError, match="intervals in the mesh here"):
        intervals_from_mesh(case.layout, replace(case.mesh, block_nodes=tuple(grids)))


def test_a_sigterm_during_the_renames_waits_until_they_are_done(tmp_path, monkeypatch):
    module = importlib.import_module("quadblock.writers.transaction")

    real = module.Transaction.commit

    def commit_while_killed(self):
        os.kill(os.getpid(), signal.SIGTERM)  # held back until every rename is done
        real(self)

    monkeypatch.setattr(module.Transaction, "commit", commit_while_killed)
    with pytest.raises(KeyboardInterrupt), transaction(handle_sigterm=True):
        for name in ("a.txt", "b.txt"):
            with atomic_path(tmp_path / name) as tmp:
                write_text(tmp, name)
    assert _files(tmp_path) == {"a.txt", "b.txt"}


def test_a_pycgns_error_names_the_users_path(tmp_path, monkeypatch):
    cgns_map = pytest.importorskip("CGNS.MAP")

    def refused(path, tree, *args, **kwargs):
        raise RuntimeError(104, f"Cannot create new file [{path}]")

    monkeypatch.setattr(cgns_map, "save", refused)
    with pytest.raises(OutputError) as info:
        write_mesh(tmp_path / "m.cgns", rectangle_2x1_case().mesh)
    target = tmp_path / "m.cgns"
    assert str(info.value) == (
        f"{target}: cannot write it: pyCGNS: Cannot create new file [{target}]"
    )
    assert _files(tmp_path) == set()


def test_a_failed_check_drops_only_that_output(tmp_path):
    with transaction():
        with pytest.raises(OutputError), atomic_path(tmp_path / "bad.png") as tmp:
            write_text(tmp, "not a png")
        with atomic_path(tmp_path / "good.txt") as tmp:
            write_text(tmp, "good")
    assert _files(tmp_path) == {"good.txt"}


CHILD = """
import sys, time
from pathlib import Path
from quadblock.writers import atomic_path
from quadblock.writers.transaction import transaction, write_text

folder = Path(sys.argv[1])
try:
    with transaction(handle_sigterm=True):
        with atomic_path(folder / "a.inp") as tmp:
            write_text(tmp, "a")
        with atomic_path(folder / "b.msh") as tmp:
            write_text(tmp, "b")
            (folder.parent / "ready").write_text("")  # the parent sends SIGTERM now
            time.sleep(30)
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_a_process_killed_by_sigterm_while_writing_leaves_nothing(tmp_path):
    import subprocess
    import time

    folder = tmp_path / "out"
    folder.mkdir()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(folder)], env=env)
    try:
        deadline = time.monotonic() + 20
        while not (tmp_path / "ready").exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert len(_files(folder)) == 2  # the two temporary files
        child.send_signal(signal.SIGTERM)
        assert child.wait(timeout=20) == 130
    finally:
        child.kill()
    assert _files(folder) == set()


def _refuse_renames_onto(monkeypatch, name: str) -> None:
    """``os.replace`` onto a path ending in ``name`` fails with EACCES."""
    real = os.replace

    def refuse(src, dst, *args, **kwargs):
        if str(dst).endswith(name):
            raise OSError(errno.EACCES, os.strerror(errno.EACCES))
        return real(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", refuse)


def test_a_failed_rename_puts_every_target_back(tmp_path, monkeypatch):
    (tmp_path / "a.txt").write_text("old a")
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "old.vts").write_text("old piece")
    _refuse_renames_onto(monkeypatch, "c.txt")
    with pytest.raises(OutputError, match=r"c\.txt: cannot write it: Permission denied"):
        with transaction():
            for name in ("a.txt", "b.txt"):
                with atomic_path(tmp_path / name) as tmp:
                    write_text(tmp, f"new {name}")
            with atomic_path(tmp_path / "m", directory=True) as folder:
                write_text(folder / "new.vts", "new piece")
            with atomic_path(tmp_path / "c.txt") as tmp:
                write_text(tmp, "new c")
    assert _files(tmp_path) == {"a.txt", "m", "m/old.vts"}
    assert (tmp_path / "a.txt").read_text() == "old a"
    assert (tmp_path / "m" / "old.vts").read_text() == "old piece"


def test_without_hard_links_a_failed_rename_still_puts_files_back(tmp_path, monkeypatch):
    (tmp_path / "a.txt").write_text("old a")

    def no_links(*args, **kwargs):
        raise OSError(errno.EPERM, os.strerror(errno.EPERM))

    monkeypatch.setattr(os, "link", no_links)
    _refuse_renames_onto(monkeypatch, "b.txt")
    with pytest.raises(OutputError), transaction():
        for name in ("a.txt", "b.txt"):
            with atomic_path(tmp_path / name) as tmp:
                write_text(tmp, "new")
    assert _files(tmp_path) == {"a.txt"}
    assert (tmp_path / "a.txt").read_text() == "old a"
