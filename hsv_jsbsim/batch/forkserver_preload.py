"""What the fork server of the local Dask clusters imports once, for all their worker processes.

:func:`hsv_jsbsim.batch.cluster.start_forkserver` starts Python's multiprocessing fork server
(:mod:`multiprocessing.forkserver`) with this module as its preload, and the clusters' worker
processes are forked from that server (Dask's ``distributed.worker.multiprocessing-method`` =
``forkserver``): the package, JSBSim and distributed are imported once in the server instead
of once in every worker (about 1.5-2 s of CPU each on this project's 2-core machine).

Importing this module in the fork server (``python -c 'from multiprocessing.forkserver
import main; main(...)'``, where it is the first preload):

* ignores SIGINT (Ctrl-C reaches the whole process group: the ``hsv`` process handles it; a
  server or a worker that handled it too printed a ``KeyboardInterrupt`` traceback).  The
  server is started with SIGINT blocked (:func:`~hsv_jsbsim.batch.cluster.start_forkserver`), so
  that a Ctrl-C during its start-up, before this line, waits here and is then dropped; it is
  unblocked once it is ignored.  The forked workers inherit the ignored SIGINT (and set it
  again in :mod:`hsv_jsbsim.batch.worker_signals`).  SIGTERM is left alone;
* sets ``JSBSIM_DEBUG`` to 0 unless it is set (JSBSim's banner at every FDM otherwise);
* imports what a worker needs: distributed's worker side, JSBSim,
  :mod:`hsv_jsbsim.batch.worker_signals` and :mod:`hsv_jsbsim.batch.worker` (the JSBSim run and
  everything it imports).

Imported anywhere else (not from the fork server's ``main``, found on the call stack) it does
nothing.
"""

from __future__ import annotations

import os
import signal
import sys
import types


def _in_forkserver() -> bool:
    """True when this import runs inside :func:`multiprocessing.forkserver.main` (the fork
    server's preload), found on the call stack."""
    frame: types.FrameType | None = sys._getframe(1)
    tail = os.path.join("multiprocessing", "forkserver.py")
    while frame is not None:
        if frame.f_code.co_name == "main" and frame.f_code.co_filename.endswith(tail):
            return True
        frame = frame.f_back
    return False


if _in_forkserver():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    import distributed.nanny  # the worker process's side of distributed
    import distributed.worker  # noqa: F401
    import jsbsim  # noqa: F401 - imported where a run first needs it otherwise

    import hsv_jsbsim.batch.worker  # the run and what it imports
    import hsv_jsbsim.batch.worker_signals  # noqa: F401
