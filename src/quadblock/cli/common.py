"""Pieces the subcommands share: reading the input, choosing a region, writing output."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from quadblock.errors import OptionError
from quadblock.geometry.domain import Domain


def add_input_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "file", type=Path, help="geometry file (.json .svg .dxf .geojson .wkt .step .iges)"
    )
    parser.add_argument(
        "--region",
        type=int,
        default=None,
        metavar="K",
        help="use only region K (1-based) of a file that holds several",
    )


def read_domains(args: argparse.Namespace) -> list[Domain]:
    """The domains of ``args.file``, or only region ``args.region``."""
    from quadblock.readers import read

    domains = read(args.file)
    if args.region is None:
        return domains
    if not 1 <= args.region <= len(domains):
        raise OptionError(f"--region {args.region}: the file holds {len(domains)} region(s)")
    return [domains[args.region - 1]]


def emit_json(data) -> None:
    json.dump(data, sys.stdout, indent=2)
    sys.stdout.write("\n")


def add_method_arguments(parser: argparse.ArgumentParser) -> None:
    from quadblock.singularities import METHODS

    parser.add_argument(
        "--method", choices=METHODS, default="ma", help="medial axis (ma) or inward offset"
    )
    parser.add_argument(
        "--size",
        type=float,
        default=None,
        metavar="H",
        help="target element size (default: 1/40 of the domain's diagonal)",
    )
