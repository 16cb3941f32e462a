"""The ``quadblock`` command: one module per subcommand, ``main(argv) -> int`` for tests.

Exit status: 0 on success, 2 on bad input (``error: ...`` on one line on stderr, nothing
written), 1 on an internal failure; a reader that closes the pipe early
(``quadblock info FILE | head -1``) ends the command quietly.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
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
    "batch": "quadblock.cli.batch",
    "completion": "quadblock.cli.completion",
}

#: The exit status of a command whose reader went away (128 + SIGPIPE, as for `cat | head`).
BROKEN_PIPE = 141


def usage_message(message: str) -> str:
    """argparse's complaint in the style of every other option error: the flag first.

    >>> usage_message("argument --size: must be a positive number, not '0'")
    "--size must be a positive number, not '0'"
    >>> usage_message("argument --size: invalid float value: 'abc'")
    "--size must be a number, not 'abc'"
    >>> usage_message("argument --smooth: invalid choice: 'x' (choose from 'none', 'laplace')")
    "--smooth must be one of none, laplace, not 'x'"
    """
    choice = re.fullmatch(r"argument (\S+): invalid choice: (.*) \(choose from (.*)\)", message)
    if choice:
        flag, value, choices = choice.groups()
        flag = flag.split("/")[-1]
        return f"{flag} must be one of {choices.replace(chr(39), '')}, not {value}"
    argument = re.fullmatch(r"argument (\S+): (.*)", message)
    if argument:
        flag, rest = argument.groups()
        flag = flag.split("/")[-1]
        if rest.startswith("invalid ") and " value: " in rest:
            kind, value = rest[len("invalid ") :].split(" value: ", 1)
            kind = {"float": "number", "int": "whole number"}.get(kind, kind)
            return f"{flag} must be a {kind}, not {value}"
        return f"{flag} {rest}"
    return message


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as ``error: ...`` with exit status 2."""

    def error(self, message: str):
        self.exit(2, f"error: {usage_message(message)}\n")


def _talk_arguments() -> _Parser:
    """--quiet and --verbose, which every subcommand takes."""
    talk = _Parser(add_help=False)
    group = talk.add_mutually_exclusive_group()
    group.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress on stderr, and no summary after mesh (default: off)",
    )
    group.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="also print each stage's wall time on stderr (default: off)",
    )
    return talk


def build_parser() -> argparse.ArgumentParser:
    from quadblock import __version__

    parser = _Parser(
        prog="quadblock",
        description="Automatic quadrilateral multiblock decomposition of 2D domains.",
    )
    parser.add_argument("--version", action="version", version=f"quadblock {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    talk = _talk_arguments()
    for name, module_name in SUBCOMMANDS.items():
        module = importlib.import_module(module_name)
        doc = module.__doc__ or name  # every subcommand module has one: its --help
        command = sub.add_parser(
            name,
            help=doc.splitlines()[0],
            description=doc,
            parents=[talk],
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(command)
        command.set_defaults(handler=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    from quadblock.cli.common import flagged

    try:
        parser = build_parser()
    except Exception as exc:
        print(f"error: internal failure building the commands ({exc})", file=sys.stderr)
        return 1
    args = parser.parse_args(argv)
    try:
        status = int(args.handler(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit where it cannot be caught
        return status
    except BrokenPipeError:
        _silence_stdout()
        return BROKEN_PIPE
    except InputError as exc:
        print(f"error: {flagged(str(exc))}", file=sys.stderr)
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


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that Python's flush at exit finds no closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout without a file descriptor (captured in tests)
        pass


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
