"""A Dask preload for the worker processes of ``hsv mc run``'s local cluster: they ignore SIGINT.

Ctrl-C in a terminal sends SIGINT to its whole foreground process group: to the ``hsv mc run``
process and to every worker process of the local :class:`distributed.LocalCluster` it started.
The ``hsv`` process handles it (the runner keeps every finished run, then closes the cluster,
which stops the workers: :mod:`hsv_jsbsim.batch.runner`); a worker that handled it too died in
its event loop and printed a ``KeyboardInterrupt`` traceback (two per worker) before
``hsv: interrupted``.  Distributed imports this module in each worker process it starts
(restarts included) and calls :func:`dask_setup` there, in the worker's main thread.

SIGTERM is left alone: the cluster stops its workers with it when it closes.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["dask_setup"]


def dask_setup(worker) -> None:
    """Ignore SIGINT in this worker process (called by distributed at worker start)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
