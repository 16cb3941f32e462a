"""The set-up of each worker of the local Dask cluster that ``quadblock batch`` starts.

A module of its own because it subclasses :class:`distributed.diagnostics.plugin.WorkerPlugin`,
and :mod:`quadblock.batching` (imported by ``import quadblock``) must not import Dask. Registered
as a plugin, the set-up also runs on every worker the nanny starts to replace a dead one.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager

from distributed.diagnostics.plugin import WorkerPlugin


class LocalWorkerSetup(WorkerPlugin):
    """Quiet Dask's loggers and pay the imports of a first mesh, once per worker process.

    Dask's loggers are set to CRITICAL: a worker whose heartbeat races the scheduler's close at
    the end of a batch logs an ERROR with a traceback (seen under load), and nothing Dask logs
    is the user's business (a case's failure is its row; a dead worker's case is retried).
    """

    name = "quadblock-local-worker"

    def setup(self, worker) -> None:
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
        warm_up()


@contextmanager
def quiet_dask_logs() -> Iterator[None]:
    """Dask's loggers at CRITICAL in this process (the local cluster's scheduler) while the
    context lasts, as :class:`LocalWorkerSetup` sets them in the workers."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def warm_up() -> None:
    """Mesh a square coarsely: the imports a first case would pay (scipy alone is 1-2 s), so
    that they are not one case's time."""
    from quadblock.pipeline import mesh
    from quadblock.readers.json_format import domains_from_dict

    (square,) = domains_from_dict({"outer": [[0, 0], [1, 0], [1, 1], [0, 1]]})
    mesh(square, method="ma", size=0.5)
