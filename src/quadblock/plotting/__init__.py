"""Pictures of each stage's results; only the CLI and users import this (matplotlib)."""

from __future__ import annotations

import os
from pathlib import Path


def save_figure(fig, path: str | os.PathLike) -> None:
    """Save ``fig`` through a temporary file, then close it."""
    import matplotlib.pyplot as plt

    from quadblock.writers import atomic_path

    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, dpi=150, bbox_inches="tight")
    plt.close(fig)


def figure(width: float = 8.0, height: float = 6.0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(width, height))
