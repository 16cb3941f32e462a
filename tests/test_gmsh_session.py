"""quadblock.gmsh_session: a model of its own, and a caller's gmsh session left as it was."""

import sys

import pytest

from quadblock.errors import MissingDependencyError
from quadblock.gmsh_session import gmsh_model, import_gmsh


def test_without_gmsh_the_error_says_what_needs_it_and_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gmsh", None)
    with pytest.raises(MissingDependencyError, match=r"^meshing needs gmsh: pip install x$"):
        import_gmsh("meshing", "pip install x")


def test_a_session_of_its_own_is_finalised():
    gmsh = pytest.importorskip("gmsh")
    assert not gmsh.isInitialized()
    with gmsh_model(gmsh, {"General.Terminal": 0}, prefix="test") as name:
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == name
        assert name.startswith("test-")
    assert not gmsh.isInitialized()


def test_a_callers_model_and_options_come_back():
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("mine")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 7.0)
        gmsh.option.setString("Geometry.OCCTargetUnit", "CM")
        options = {"Mesh.MeshSizeMax": 0.5, "Geometry.OCCTargetUnit": "MM"}
        with gmsh_model(gmsh, options, prefix="test") as name:
            assert gmsh.option.getNumber("Mesh.MeshSizeMax") == 0.5
            assert gmsh.option.getString("Geometry.OCCTargetUnit") == "MM"
        assert gmsh.isInitialized()
        assert gmsh.model.getCurrent() == "mine" and name not in gmsh.model.list()
        assert gmsh.option.getNumber("Mesh.MeshSizeMax") == 7.0
        assert gmsh.option.getString("Geometry.OCCTargetUnit") == "CM"
    finally:
        gmsh.finalize()
