"""Print a shell completion script: ``eval "$(quadblock completion bash)"``.

For zsh: ``quadblock completion zsh > ~/.zfunc/_quadblock`` with ``~/.zfunc`` in ``fpath``.
The script is generated from the command line's own options by shtab, so it never drifts
from them.
"""

from __future__ import annotations

import argparse

#: Shells shtab writes scripts for.
SHELLS = ("bash", "zsh", "tcsh")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("shell", choices=SHELLS, help="the shell to complete in")


def run(args: argparse.Namespace) -> int:
    import shtab

    from quadblock.cli.main import build_parser

    print(shtab.complete(build_parser(), shell=args.shell))
    return 0
