"""+/- pairs added one at a time while each helps (issue 12 item 3, the paper's Fig. 31
remark): a layout with two strongly distorted blocks gets a pair in each.

The 'B' glyph of the corpus has no singularity; each of its two bowls is one block 8-9 times
longer than wide. One pair (in the lower bowl) left the upper bowl's elements sheared, 88 %
above scaled Jacobian 0.95 and a minimum of 0.67; a second pair, in the block then the most
distorted, makes it 97 % and 0.85.
"""

from __future__ import annotations

import math
from pathlib import Path

import quadblock

CORPUS = Path(__file__).parent / "corpus"


def test_each_bowl_of_the_b_glyph_gets_a_pair():
    (domain,) = quadblock.read(CORPUS / "glyph_B.json")
    result = quadblock.mesh(domain, method="ma", size=domain.tolerance.diagonal / 40)
    added = [n for n in result.layout.notes if n.startswith("a +/- pair is added")]
    assert len(added) == 2
    assert sorted(node["valence"] for node in result.singular_nodes()) == [3, 3, 5, 5]
    summary = result.quality.summary()
    assert summary["scaled_jacobian_pct_above_0.95"] > 95.0
    assert summary["scaled_jacobian_min"] > 0.8


def test_where_no_pair_is_kept_the_next_distorted_block_is_tried():
    # The 'g' glyph's most distorted block (19.5 times longer than wide) admits no interval
    # assignment with a pair in it; the blocks after it in that order take one each.
    (domain,) = quadblock.read(CORPUS / "glyph_g_lower.json")
    result = quadblock.mesh(domain, method="ma", size=math.sqrt(domain.area / 800))
    notes = [n for n in result.layout.notes if "+/- pair" in n]
    assert "meshes no better" in notes[0] and "no mesh" in notes[0]
    assert sum(n.startswith("a +/- pair is added") for n in notes) == 2
    assert result.quality.summary()["scaled_jacobian_pct_above_0.95"] > 95.0
