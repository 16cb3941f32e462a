"""Progress of the pipeline's stages, told to whoever asked: the library itself never prints.

:func:`quadblock.mesh` and :func:`quadblock.decompose` take ``progress=``, a callable that
receives one :class:`StageEvent` when a stage starts and one when it ends. The command line
connects it to a progress bar on stderr; a notebook or a GUI can connect its own.

>>> events = []
>>> with stage(events.append, "reading"):
...     pass
>>> [(e.stage, e.finished) for e in events]
[('reading', False), ('reading', True)]
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

#: The stages in the order a run of ``quadblock mesh`` meets them. "meshing" is the interval
#: assignment, the transfinite blocks, the smoothing and the validation of one layout
#: (:func:`quadblock.meshing.pipeline.mesh_layout`), "smoothing" its smoothing inside it; a
#: layout whose mesh fails gives "partition" and "meshing" again for the next layout.
STAGES = ("reading", "singularities", "partition", "meshing", "smoothing", "quality", "writing")


@dataclass(frozen=True)
class StageEvent:
    """A stage started (``finished`` false) or ended (``seconds`` its wall time).

    Attributes
    ----------
    stage : str
        One of :data:`STAGES`.
    finished : bool
    seconds : float
        Wall time of the stage when ``finished``, else 0.
    detail : str
        What the stage works on (a file name, an element count), possibly empty.
    """

    stage: str
    finished: bool
    seconds: float = 0.0
    detail: str = ""


#: What ``progress=`` takes.
ProgressCallback = Callable[[StageEvent], None]


@contextmanager
def stage(progress: ProgressCallback | None, name: str, detail: str = "") -> Iterator[None]:
    """Tell ``progress`` that stage ``name`` starts, and that it ended when the block exits.

    An exception ends the block without the end event: the run stopped in that stage.
    ``progress=None`` tells nobody.
    """
    if progress is None:
        yield
        return
    progress(StageEvent(name, False, detail=detail))
    t0 = time.perf_counter()
    yield
    progress(StageEvent(name, True, time.perf_counter() - t0, detail))
