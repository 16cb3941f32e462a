"""``python -m quadblock``: the same command line as ``quadblock``."""

from quadblock.cli.main import run

run()
