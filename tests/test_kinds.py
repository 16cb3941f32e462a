"""The string kinds of the model are enums that compare equal to the strings they replace."""

import json

import pytest

from quadblock.layout.model import LayoutVertex, VertexKind
from quadblock.readers.json_format import domains_from_dict
from quadblock.singularity_model import METHODS, Method, SingularitySet


def test_a_vertex_kind_given_as_a_string_becomes_a_vertex_kind():
    vertex = LayoutVertex((0.0, 0.0), "junction")
    assert vertex.kind is VertexKind.JUNCTION
    assert vertex.kind == "junction" and f"{vertex.kind}" == "junction"
    assert json.dumps({"kind": vertex.kind}) == '{"kind": "junction"}'


def test_an_unknown_vertex_kind_is_refused():
    with pytest.raises(ValueError, match="'t-junction' is not a valid VertexKind"):
        LayoutVertex((0.0, 0.0), "t-junction")


def test_a_singularity_set_names_its_method_by_the_enum():
    (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    found = SingularitySet(square, "offset", 0.25, ())
    assert found.method is Method.OFFSET and found.method == "offset"
    assert METHODS == ("ma", "offset") and all(type(m) is str for m in METHODS)
    with pytest.raises(ValueError, match="'paving' is not a valid Method"):
        SingularitySet(square, "paving", 0.25, ())
