"""Stability along a JSBSim script: the run, its no-kick baseline, and the frozen-time comparison.

:func:`run_trajectory` runs a script with the p_rms injection (:func:`hsv_jsbsim.jsbsim.simulation.run_script`,
recording the script's commands, :data:`~hsv_jsbsim.jsbsim.simulation.COMMAND_PROPERTIES`), then
the same script without its kicks (the baseline: same fluctuation, seed, time step and record
interval), and hands both to :func:`hsv_jsbsim.stability.trajectory.stability_along`, which
subtracts the baseline (exact by superposition while the lateral motion is linear) and compares
the frozen-time predictions with the growth measured in windows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import KICKS_SUFFIX, kick_baseline_name
from hsv_jsbsim.jsbsim.simulation import COMMAND_PROPERTIES, DEFAULT_BETA_LIMIT_DEG, run_script
from hsv_jsbsim.stability.trajectory import stability_along, windows_frame

__all__ = ["KICKS_SUFFIX", "NOKICK_SUFFIX", "TrajectoryRun", "baseline_script", "run_trajectory"]

#: A script ``<stem>_kicks.xml`` has the baseline ``<stem>.xml`` (the script writer's rule,
#: :func:`hsv_jsbsim.jsbsim.aircraft.kick_baseline_name`), and a script ``<stem>.xml`` with a file
#: ``<stem>_nokick.xml`` beside it (a hand-written pair) has that one.
NOKICK_SUFFIX = "_nokick"


@dataclass
class TrajectoryRun:
    """What :func:`run_trajectory` returns: ``along`` (the instant table of
    :func:`~hsv_jsbsim.stability.trajectory.stability_along`, with the windows and the summary in
    its attrs), ``history`` (the run's time history), ``baseline`` (the baseline's, or None)."""

    along: pd.DataFrame
    history: pd.DataFrame
    baseline: pd.DataFrame | None

    @property
    def windows(self) -> pd.DataFrame:
        """The window table (:func:`~hsv_jsbsim.stability.trajectory.windows_frame`)."""
        return windows_frame(self.along)

    @property
    def summary(self) -> dict:
        """The integrated amplification over the run and the window counts."""
        return dict(self.along.attrs.get("summary") or {})


def baseline_script(script_path) -> Path | None:
    """The no-kick baseline of a script, found by its name: ``<stem>_nokick.xml`` beside it, else
    for ``<stem>_kicks.xml`` the file ``<stem>.xml``; None when neither exists."""
    p = Path(script_path)
    cand = [p.with_name(p.stem + NOKICK_SUFFIX + p.suffix)]
    kicked = kick_baseline_name(str(p))
    if kicked is not None:
        cand.append(Path(kicked))
    for c in cand:
        if c.is_file():
            return c
    return None


def run_trajectory(
    script_path,
    fluctuation=None,
    seed=None,
    *,
    root_dir=None,
    baseline="auto",
    duration_s=None,
    beta_limit_deg=DEFAULT_BETA_LIMIT_DEG,
    vehicle=None,
    sample_s=0.1,
    window_s=None,
    segments=None,
    history=None,
) -> TrajectoryRun:
    """Run ``script_path`` and its baseline in JSBSim and compare the frozen-time stability along it.

    Parameters
    ----------
    script_path : path of a JSBSim script (e.g. ``scripts/htv2_like_glide_50km_to_20km_kicks.xml``).
    fluctuation, seed : the injection (:func:`hsv_jsbsim.jsbsim.simulation.run_script`); the baseline
        gets the same (a broadband run the same g sequence, so the difference is the free response).
        ``seed=None`` draws one seed for both runs (kept in ``history.attrs["seed"]``).
    root_dir : JSBSim root (default: the folder above ``scripts/``).
    baseline : ``"auto"`` (:func:`baseline_script`; none found: no baseline, and the notes say so),
        ``"none"``/None, or a script path.
    duration_s : cut both runs shorter [s]; ``beta_limit_deg`` [deg] stops a diverging run.
    vehicle : the vehicle of the predictions (default: the script's aircraft's).
    sample_s, window_s, segments : see :func:`~hsv_jsbsim.stability.trajectory.stability_along`.
    history : a recorded run to use instead of running the script (its baseline still runs
        unless ``baseline`` is ``"none"``).

    Returns :class:`TrajectoryRun`.
    """
    p = Path(script_path)
    if history is None and not p.is_file():
        raise InputError(f"no JSBSim script {str(p)!r}")
    if baseline is None or (isinstance(baseline, str) and baseline == "none"):
        base_path = None
    elif isinstance(baseline, str) and baseline == "auto":
        base_path = baseline_script(p)
    else:
        base_path = Path(baseline)
        if not base_path.is_file():
            raise InputError(f"no baseline script {str(base_path)!r}")
    if base_path is not None and base_path.resolve() == p.resolve():
        raise InputError(f"the baseline {str(base_path)!r} is the script itself")
    kw = dict(root_dir=root_dir, beta_limit_deg=beta_limit_deg, duration_s=duration_s)
    if history is None and seed is None:
        # one seed for both runs: with a fresh one each, a broadband run and its baseline would
        # get different noise and their difference would not be the free response
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    if history is None:
        history = run_script(p, fluctuation, seed, record_properties=COMMAND_PROPERTIES, **kw)
        fl_used = fluctuation
    else:
        fl_used = history.attrs.get("fluctuation") if fluctuation is None else fluctuation
        seed = history.attrs.get("seed") if seed is None else seed
    base = None
    if base_path is not None:
        if duration_s is None and len(history):  # a recorded run: the baseline as long as it
            kw["duration_s"] = float(history["time_s"].iloc[-1])
        base = run_script(base_path, fl_used, seed, record_properties=COMMAND_PROPERTIES, **kw)
    along = stability_along(
        history,
        vehicle,
        fl_used if fl_used is not None else None,
        baseline=base,
        sample_s=sample_s,
        window_s=window_s,
        segments=segments,
    )
    along.attrs["script"] = str(p)
    along.attrs["baseline_script"] = None if base_path is None else str(base_path)
    if base_path is None:
        along.attrs["notes"] = [*along.attrs.get("notes", []), f"no baseline script found for {p.name}"]
    return TrajectoryRun(along=along, history=history, baseline=base)
