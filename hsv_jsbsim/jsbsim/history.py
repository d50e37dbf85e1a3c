"""A run's time history: the frame, its metadata (divergence, drift, growth rate), files.

:func:`history` turns the arrays of the step loop (:mod:`hsv_jsbsim.jsbsim.loop`) into the
:class:`pandas.DataFrame` of :data:`COLUMNS` with its ``attrs``; :func:`save_history` /
:func:`load_history` write and read it (CSV with a JSON sidecar, or Parquet with the attrs in
its metadata) through :func:`hsv_jsbsim.io.files.atomic_output`.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_output
from hsv_jsbsim.io.jsonsafe import to_jsonable
from hsv_jsbsim.stability.growth import GrowthWarning, estimate_growth
from hsv_jsbsim.stability.mechanism import bounded_growth
from hsv_jsbsim.units import DEG_PER_RAD, FT_M, PSF_PA

__all__ = ["COLUMNS", "COLUMN_NOTES", "RECORD", "SURFACE_CHANNELS", "history", "save_history", "load_history"]

#: Columns of every time history, in order.
COLUMNS = (
    "time_s",
    "beta_deg",
    "alpha_deg",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "phi_deg",
    "theta_deg",
    "psi_deg",
    "altitude_m",
    "mach",
    "qbar_Pa",
    "L_injected_Nm",
    "N_injected_Nm",
    "elevator_pos_deg",
    "aileron_pos_deg",
    "rudder_pos_deg",
    "surfaces_at_stop",
)
#: Meaning of the columns after the recorded state (:data:`RECORD`).
COLUMN_NOTES = {
    "L_injected_Nm": "roll moment injected over the step that starts at this row [N m]",
    "N_injected_Nm": "yaw moment injected over the step that starts at this row [N m]",
    "elevator_pos_deg": "elevator channel after SAS and channel limits, fcs/elevator-pos-deg [deg] (NaN: none)",
    "aileron_pos_deg": "aileron channel after SAS and channel limits, fcs/aileron-pos-deg [deg] (NaN: none)",
    "rudder_pos_deg": "rudder channel after SAS and channel limits, fcs/rudder-pos-deg [deg] (NaN: none)",
    "surfaces_at_stop": "number of control surfaces (fcs/<surface>-pos-deg) at a deflection limit "
    "(within loop.STOP_TOL_DEG); NaN when the surfaces are not known",
}
#: The channels whose positions are recorded, in the order of their columns.
SURFACE_CHANNELS = ("elevator", "aileron", "rudder")
#: JSBSim state properties the loop records (column -> (property, factor to the column unit)),
#: in the order of :data:`COLUMNS` between time and the injected moments.
RECORD = (
    ("beta_deg", "aero/beta-rad", DEG_PER_RAD),
    ("alpha_deg", "aero/alpha-rad", DEG_PER_RAD),
    ("p_rad_s", "velocities/p-rad_sec", 1.0),
    ("q_rad_s", "velocities/q-rad_sec", 1.0),
    ("r_rad_s", "velocities/r-rad_sec", 1.0),
    ("phi_deg", "attitude/phi-rad", DEG_PER_RAD),
    ("theta_deg", "attitude/theta-rad", DEG_PER_RAD),
    ("psi_deg", "attitude/psi-rad", DEG_PER_RAD),
    ("altitude_m", "position/h-sl-ft", FT_M),
    ("mach", "velocities/mach", 1.0),
    ("qbar_Pa", "aero/qbar-psf", PSF_PA),
)


def history(out, diverged, attrs, spec, growth_window_s):
    """The time history of a run with its metadata: divergence, drift, growth rate, saturation.

    ``attrs`` gains ``diverged`` (the run stopped at its beta or alpha limit or turned
    non-finite: a departure), ``diverged_time_s``, the drifts, the growth rate (``k_*``, with
    ``k_saturated`` and ``k_plateau_deg``: the trailing plateau of |beta| [deg] that
    :func:`~hsv_jsbsim.stability.growth.estimate_growth` found, NaN if none), ``beta_bounded``
    and ``saturation_amplitude_deg`` [deg] (:func:`hsv_jsbsim.stability.mechanism.bounded_growth`:
    beta grew and then stopped growing, at that level; False/NaN for a diverged run) and
    ``saturated_share``: the share of recorded rows with any control surface at a stop (NaN
    when the surfaces are not known).
    """
    df = _frame(out)
    attrs["diverged"] = bool(diverged)
    attrs["diverged_time_s"] = float(df["time_s"].iloc[-1]) if diverged and len(df) else None
    attrs.update(_drift_attrs(df))
    attrs.update(_growth_attrs(df, spec.periodic_freq_hz if spec is not None else None, growth_window_s))
    stop = df["surfaces_at_stop"].to_numpy(dtype=float)
    attrs["saturated_share"] = float(np.mean(stop > 0)) if stop.size and np.all(np.isfinite(stop)) else float("nan")
    bounded, amp = (
        bounded_growth(df["time_s"].to_numpy(), df["beta_deg"].to_numpy(), attrs.get("k_plateau_deg", float("nan")))
        if not diverged and len(df)
        else (False, float("nan"))
    )
    attrs["beta_bounded"] = bool(bounded)
    attrs["saturation_amplitude_deg"] = float(amp)
    df.attrs.update(to_jsonable(attrs))
    return df


def _frame(out):
    """:data:`COLUMNS`, then any extra recorded columns in their order."""
    return pd.DataFrame({c: out[c] for c in (*COLUMNS, *(k for k in out if k not in COLUMNS))})


def _growth_attrs(df, freq_hz, window_s=None):
    """The run's growth rate by :func:`hsv_jsbsim.stability.growth.estimate_growth`, which
    chooses its own window unless ``window_s`` is given: k, its 95 % interval, verdict and
    reason.  With a periodic forcing whose record holds too few periods for the one-period map,
    the state-norm fit is used and ``k_note`` says so."""
    res = {
        "k_log10_per_s": float("nan"),
        "k_ci_log10_per_s": [float("nan"), float("nan")],
        "k_verdict": "undetermined",
        "k_reason": "",
        "k_method": None,
        "k_too_short": True,
        "k_spread_log10_per_s": float("nan"),
        "k_r_squared": float("nan"),
        "k_window_s": None,
        "k_note": "",
        "k_saturated": False,
        "k_plateau_deg": float("nan"),
    }
    t, beta = df["time_s"].to_numpy(), df["beta_deg"].to_numpy()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GrowthWarning)
            est = estimate_growth(t, beta, freq_hz=freq_hz, window_s=window_s)
    except InputError as exc:
        if freq_hz is None:
            res["k_note"] = res["k_reason"] = str(exc)
            return res
        # too few forcing periods for the one-period map (a fast decay into round-off, or an
        # early divergence): the state-norm fit, and the note says so
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", GrowthWarning)
                est = estimate_growth(t, beta, freq_hz=None, window_s=window_s)
        except InputError as exc2:
            res["k_note"] = res["k_reason"] = f"{exc}; state-norm fit: {exc2}"
            return res
        res["k_note"] = f"state-norm fit: {exc}"
    res.update(
        k_log10_per_s=float(est.k_log10_per_s),
        k_ci_log10_per_s=[float(x) for x in est.k_ci_log10_per_s],
        k_verdict=est.verdict,
        k_reason=est.reason,
        k_method=est.method,
        k_too_short=bool(est.too_short),
        k_spread_log10_per_s=float(est.spread_log10_per_s),
        k_r_squared=float(est.r_squared),
        k_n_periods=float(est.n_periods),
        k_window_s=[float(est.window_s[0]), float(est.window_s[1])],
        k_saturated=bool(est.saturated),
        k_plateau_deg=float(est.plateau_amplitude),
    )
    return res


def _drift_attrs(df):
    if len(df) == 0:
        return {}
    return {
        "altitude_drift_m": float(df["altitude_m"].iloc[-1] - df["altitude_m"].iloc[0]),
        "mach_drift": float(df["mach"].iloc[-1] - df["mach"].iloc[0]),
        "alpha_drift_deg": float(df["alpha_deg"].iloc[-1] - df["alpha_deg"].iloc[0]),
        "altitude_max_dev_m": float(np.max(np.abs(df["altitude_m"] - df["altitude_m"].iloc[0]))),
        "mach_max_dev": float(np.max(np.abs(df["mach"] - df["mach"].iloc[0]))),
        "alpha_max_dev_deg": float(np.max(np.abs(df["alpha_deg"] - df["alpha_deg"].iloc[0]))),
    }


def save_history(df: pd.DataFrame, path) -> Path:
    """Write a time history to ``.csv`` or ``.parquet`` with its ``attrs``.

    Parquet keeps ``attrs`` in the file's metadata; CSV gets them in a sidecar
    ``<path>.json``.  Each file is written through :func:`hsv_jsbsim.io.files.atomic_output`
    (a temporary name renamed on success: nothing half-written on error).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise InputError(f"output {str(p)!r} must end in .csv or .parquet")
    if not p.parent.exists():
        raise InputError(f"output folder {str(p.parent)!r} does not exist")
    meta = json.dumps(to_jsonable(dict(df.attrs)))
    if suffix == ".csv":
        with atomic_output(p) as tmp, atomic_output(p.with_name(p.name + ".json")) as side_tmp:
            df.to_csv(tmp, index=False, float_format="%.12g")
            Path(side_tmp).write_text(meta)
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(df, preserve_index=False)
        md = dict(table.schema.metadata or {})
        md[b"hsv_jsbsim_attrs"] = meta.encode()
        with atomic_output(p) as tmp:
            pq.write_table(table.replace_schema_metadata(md), tmp)
    return p


def load_history(path) -> pd.DataFrame:
    """Read a time history written by :func:`save_history`, ``attrs`` included."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"no time history {str(p)!r}")
    suffix = p.suffix.lower()
    if suffix == ".csv":
        df = pd.read_csv(p)
        side = p.with_name(p.name + ".json")
        if side.is_file():
            df.attrs.update(json.loads(side.read_text()))
    elif suffix == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(p)
        df = table.to_pandas()
        md = table.schema.metadata or {}
        df.attrs.clear()
        if b"hsv_jsbsim_attrs" in md:
            df.attrs.update(json.loads(md[b"hsv_jsbsim_attrs"].decode()))
    else:
        raise InputError(f"time history {str(p)!r} must end in .csv or .parquet")
    missing = [c for c in ("time_s", "beta_deg") if c not in df.columns]
    if missing:
        raise InputError(f"time history {str(p)!r} lacks columns {missing}")
    return df
