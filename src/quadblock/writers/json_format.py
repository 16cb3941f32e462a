"""Write domains in the project's JSON format (schema in ``docs/json-format.md``)."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence

from quadblock.geometry.domain import Domain, Loop
from quadblock.writers import atomic_path
from quadblock.writers.transaction import write_text

FORMAT_NAME = "quadblock-domain"
FORMAT_VERSION = 1


def loop_to_dict(loop: Loop) -> dict:
    curves = []
    for curve, name in zip(loop.curves, loop.names, strict=True):
        item = curve.to_dict()
        if name is not None:
            item["name"] = name
        curves.append(item)
    return {"curves": curves}


def domains_to_dict(domains: Sequence[Domain]) -> dict:
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "domains": [
            {
                **({"name": d.name} if d.name else {}),
                "outer": loop_to_dict(d.outer),
                "holes": [loop_to_dict(h) for h in d.holes],
            }
            for d in domains
        ],
    }


def write_json(path: str | os.PathLike, domains: Sequence[Domain] | Domain) -> None:
    """Write one or several domains; the file appears whole or not at all."""
    if isinstance(domains, Domain):
        domains = [domains]
    with atomic_path(path) as tmp:
        write_text(tmp, json.dumps(domains_to_dict(domains), indent=1) + "\n")
