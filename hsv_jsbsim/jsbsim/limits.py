"""How long one JSBSim run may be: the one definition, used by ``hsv simulate``, ``hsv run`` and
the Monte Carlo study files.

A run's history is held in memory (one row every few steps, every step with broadband
forcing), and a run is one process's work: :data:`MAX_DURATION_S` (a glide across the
atmosphere takes under an hour) and :data:`MAX_STEPS` (duration / dt) bound it.
"""

from __future__ import annotations

import math

from hsv_jsbsim.errors import InputError

__all__ = ["MAX_DURATION_S", "MAX_STEPS", "check_run_length"]

#: Longest simulated time of one run [s].
MAX_DURATION_S = 1e4
#: Most JSBSim time steps of one run (duration / dt).
MAX_STEPS = 5_000_000


def check_run_length(duration_s: float, dt_s: float | None = None, *, what: str = "duration") -> None:
    """InputError unless ``duration_s`` [s] is in (0, :data:`MAX_DURATION_S`] and, with ``dt_s``
    [s], the run has at most :data:`MAX_STEPS` steps."""
    d = float(duration_s)
    if not (math.isfinite(d) and 0.0 < d <= MAX_DURATION_S):
        raise InputError(f"{what} = {d!r} s is outside the range above 0 to {MAX_DURATION_S:g} s")
    if dt_s is not None and d / float(dt_s) > MAX_STEPS:
        raise InputError(
            f"{what} {d:g} s at a time step of {float(dt_s):g} s is {d / float(dt_s):.3g} JSBSim steps, more than "
            f"{MAX_STEPS:.0e}: a shorter run or a larger step"
        )
