"""The ``quadblock`` command: one module per subcommand, ``main(argv) -> int`` for tests.

Exit status: 0 on success, 2 on bad input (``error: ...`` on one line on stderr, nothing
written), 1 on an internal failure.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from quadblock.errors import InputError, QuadblockError

#: subcommand name -> module with ``add_arguments(parser)`` and ``run(args) -> int``.
SUBCOMMANDS = {
    "info": "quadblock.cli.info",
    "singularities": "quadblock.cli.singularities",
    "blocks": "quadblock.cli.blocks",
    "mesh": "quadblock.cli.mesh",
    "compare": "quadblock.cli.compare",
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as ``error: ...`` with exit status 2."""

    def error(self, message: str):
        self.exit(2, f"error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from quadblock import __version__

    parser = _Parser(
        prog="quadblock",
        description="Automatic quadrilateral multiblock decomposition of 2D domains.",
    )
    parser.add_argument("--version", action="version", version=f"quadblock {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, module_name in SUBCOMMANDS.items():
        module = importlib.import_module(module_name)
        command = sub.add_parser(
            name, help=module.__doc__.splitlines()[0], description=module.__doc__
        )
        module.add_arguments(command)
        command.set_defaults(handler=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    try:
        parser = build_parser()
    except Exception as exc:
        print(f"error: internal failure building the commands ({exc})", file=sys.stderr)
        return 1
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except QuadblockError as exc:
        print(f"error: internal: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        print(f"error: internal failure ({type(exc).__name__}: {exc})", file=sys.stderr)
        return 1


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
