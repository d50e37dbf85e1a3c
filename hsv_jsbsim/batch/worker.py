"""One Monte Carlo run, inside a worker: the JSBSim run; and the reduced-model predictions.

:func:`evaluate` is what :func:`hsv_jsbsim.batch.runner.run_one` does for a run specification.
It calls the physics modules and implements none of them; the predictions come from
:func:`hsv_jsbsim.jsbsim.predictions.predicted_growth_batch` (whose batch of one is
``predicted_growth``, as for ``hsv simulate``).  In a study the two halves run apart: the Dask
task (:func:`run_on_worker` of :func:`run_without_predictions`) flies the run in a worker
process, and the study's client adds the predictions for all the runs of a part at once
(:func:`predict_rows`), each row bit for bit what :func:`evaluate` gives for that run alone.
A worker process imports this module (not the runner, the store or the predictions: only
what a run needs).  The row:

* ``k_jsbsim``: :func:`hsv_jsbsim.jsbsim.simulation.simulate` (trimmed start, Adams-Bashforth
  integrators, the fluctuation injected each step) and its growth rate
  ``attrs["k_log10_per_s"]`` (:func:`hsv_jsbsim.stability.growth.estimate_growth`: the stroboscopic
  one-period-map fit for a single forcing frequency, the state-norm fit otherwise); a run that
  diverged before three forcing periods, where that fit is impossible, gets the state-norm fit
  of its record instead (``note`` says so);
* ``k_mathieu``: the paper's 1-DOF equation beta'' + (a + s b g(t)) beta = 0 (Wei & Huang,
  Eq. 9) with a, b from :func:`hsv_jsbsim.prms.levels.mathieu_coefficients` at the run's Mach,
  altitude and angle of attack (the trimmed alpha of the JSBSim run) and s = ``prms_scale``:
  :func:`hsv_jsbsim.stability.mathieu.growth_rate` (exact Floquet) for ``"sine"``; the same with b = 0
  for ``"none"`` and the forced ``"sine-additive"`` (a forced, non-parametric term does not
  change the homogeneous equation's growth); the small-noise asymptotic Lyapunov exponent
  :func:`hsv_jsbsim.stability.mathieu.asymptotic_lyapunov` with the run's Ornstein-Uhlenbeck spectrum
  (unit variance, the JSBSim run's tau) for ``"broadband"``;
* ``mechanism`` (:func:`hsv_jsbsim.jsbsim.predictions.run_mechanism_attrs`): the linear
  mechanism of the 4-state lateral model at the run's trim (``mechanism_linear``: unforced
  eigenvalues, ``k_lateral_unforced``, and the forced k) overridden by what the run did (its
  departure, ``diverged``, and its control saturation, ``saturated_share``), with
  ``mechanism_paper`` (the 1-DOF form's: ``a < 0`` is a static divergence), the estimator's
  interval and verdict of k_jsbsim, and ``resonance_bounded`` / ``saturation_amplitude_deg``;
* ``k_lateral``: the 4-state lateral Floquet model of :mod:`hsv_jsbsim.stability.lateral` at the run's
  trim (alpha and elevator), ``growth_rate(freq_hz, scale)`` with scale 0 when there is no
  parametric term; NaN with a note for ``"broadband"`` and ``"multi-sine"``.

A CG offset ``cg_offset_m`` builds a copy of the vehicle whose CG is moved along body x by that
many metres (mass and inertia tensor about the CG unchanged: a ballast shift whose
parallel-axis change is neglected); its aero database, JSBSim aircraft and Mathieu
coefficients are all taken about the moved CG (each distinct offset writes its own aircraft
once, in the simulation's cache).

Per worker (``cache``): the vehicles and their resolved aircraft are kept between runs, and
so are the loaded JSBSim FDMs
(:class:`hsv_jsbsim.jsbsim.fdm.FDMPool`, one per aircraft, reset before each run so that the
run is bit for bit the one a freshly loaded FDM flies: :func:`hsv_jsbsim.jsbsim.fdm.reset_state`).
"""

from __future__ import annotations

import logging
import math
import os
import threading
import time
import warnings

import numpy as np

from hsv_jsbsim import __version__
from hsv_jsbsim.batch.envelope import check_aircraft_covers
from hsv_jsbsim.batch.fingerprint import code_fingerprint
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim import simulation
from hsv_jsbsim.stability import growth
from hsv_jsbsim.vehicle.geometry import Vehicle, load_vehicle

# The predictions (hsv_jsbsim.jsbsim.predictions, and with it scipy.signal, scipy.interpolate,
# the aero database) are imported where they are used: a study's workers do not predict, and
# a worker process that imports only what a run needs starts a second sooner.


def _vehicle(name: str, cg_offset_m: float, cache: dict):
    """The vehicle ``name`` (a name or path), with its CG moved by ``cg_offset_m`` along x."""
    key = ("vehicle", name, float(cg_offset_m))
    if key in cache:
        return cache[key]
    base = cache.get(("vehicle", name, 0.0)) or load_vehicle(name)
    cache[("vehicle", name, 0.0)] = base
    if cg_offset_m == 0.0:
        return base
    mp = base.mass_properties()
    cg = np.asarray(mp.cg, dtype=float) + np.array([float(cg_offset_m), 0.0, 0.0])
    tag = f"{abs(cg_offset_m) * 1000:.3f}".replace(".", "p")
    v = Vehicle(
        f"{base.name}_cg{'f' if cg_offset_m > 0 else 'a'}{tag}mm",
        base.vertices_m,
        base.faces,
        face_names=base.facets.names,
        control_surfaces=base.control_surfaces,
        density_kg_m3=base.density_kg_m3,
        s_ref_m2=base.s_ref_m2,
        b_ref_m=base.b_ref_m,
        c_ref_m=base.c_ref_m,
        sas=base.sas,
        mass_kg=mp.mass,
        cg_m=cg,
        inertia_kg_m2=np.asarray(mp.inertia),
        allow_unphysical=True,
        source=base.source,
        description=f"{base.name} with the CG moved {cg_offset_m:+g} m along body x",
    )
    cache[key] = v
    return v


def _aircraft(vehicle, assumptions: str, cache: dict):
    """The vehicle's JSBSim aircraft, resolved (written once if missing) on this worker's first
    run of it, and checked to cover the envelope the study was checked against."""
    key = ("aircraft", vehicle.name, id(vehicle), assumptions)
    if key not in cache:
        ref = simulation.resolve_aircraft(vehicle, assumptions)
        check_aircraft_covers(simulation.aircraft_envelope(ref.xml_path), vehicle.name, str(ref.xml_path))
        cache[key] = ref
    return cache[key]


def _fdm_pool(cache: dict):
    """This worker's pool of loaded JSBSim FDMs (built here: an FDM cannot be pickled)."""
    if "fdm_pool" not in cache:
        cache["fdm_pool"] = simulation.FDMPool()
    return cache["fdm_pool"]


def _fluctuation(spec: dict) -> dict | None:
    model = spec["fluctuation"]
    if model == "none":
        return None
    out = {"model": model, "scale": float(spec["prms_scale"]), "amplitude": spec.get("fluctuation_amplitude", "peak")}
    if model != "broadband":
        out["freq_hz"] = float(spec["freq_hz"])
    return out


#: The key of a row from ``evaluate(..., predict=False)`` that holds what its predictions need.
PENDING = "_predict"


def evaluate(spec: dict, cache: dict, *, predict: bool = True) -> dict:
    """The result row of one run (see :func:`hsv_jsbsim.batch.runner.run_one`).

    ``predict=False``: the JSBSim run only; the row lacks the reduced-model columns and holds
    under :data:`PENDING` what :func:`predict_rows` needs to add them (a study's client adds them
    for many runs at once).  ``predict=True`` is that followed by ``predict_rows([row])``, and
    raises what the predictions raise."""
    row = _fly(spec, cache)
    if predict:
        err = predict_rows([row], cache)[0]
        if err is not None:
            raise err
    return row


def _fly(spec: dict, cache: dict) -> dict:
    """The JSBSim run of ``spec`` and what follows from it alone (the row without predictions)."""
    vehicle = _vehicle(spec["vehicle"], float(spec["cg_offset_m"]), cache)
    ref = _aircraft(vehicle, "full", cache)
    notes = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        df = simulation.simulate(
            vehicle,
            spec["altitude_m"],
            spec["mach"],
            alpha_deg=spec["alpha_deg"],
            beta0_deg=spec["beta0_deg"],
            duration_s=spec["duration_s"],
            dt_s=spec["dt_s"],
            fluctuation=_fluctuation(spec),
            seed=int(spec["seed"]),
            assumptions=spec["assumptions"],
            root_dir=ref.root_dir,
            fdm_pool=_fdm_pool(cache),
        )
        sim_time_s = time.perf_counter() - t0
    attrs = df.attrs
    alpha_c = (
        float(attrs.get("alpha_trim_deg", spec["alpha_deg"]))
        if spec["assumptions"] == "full"
        else float(spec["alpha_deg"])
    )
    k_jsbsim = float(attrs.get("k_log10_per_s", math.nan))
    ci = list(attrs.get("k_ci_log10_per_s") or [math.nan, math.nan])
    verdict = str(attrs.get("k_verdict") or "undetermined")
    if math.isnan(k_jsbsim) and len(df) >= 8:
        # a run that diverged before the one-period map could be fitted: its state-norm
        # growth (growth.estimate_growth, method "norm") is still the rate it left at
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", growth.GrowthWarning)
                est = growth.estimate_growth(df["time_s"].to_numpy(), df["beta_deg"].to_numpy(), method="norm")
            k_jsbsim = float(est.k_log10_per_s)
            ci, verdict = [float(x) for x in est.k_ci_log10_per_s], est.verdict
            notes.append(
                f"k_jsbsim by the state-norm fit over {df['time_s'].iloc[-1]:.3g} s "
                f"({attrs.get('k_note') or 'no one-period-map fit'})"
            )
        except Exception as exc:  # noqa: BLE001 - recorded, the row keeps NaN
            notes.append(f"{attrs.get('k_note') or 'no k'}; norm fit impossible: {exc}")
    else:
        if attrs.get("k_note"):
            notes.append(str(attrs["k_note"]))
        if attrs.get("k_too_short"):
            notes.append("k_jsbsim from a record too short to judge")
    beta = df["beta_deg"].to_numpy(dtype=float)
    row = {
        "k_jsbsim": k_jsbsim,
        "k_jsbsim_ci_lo": float(ci[0]),
        "k_jsbsim_ci_hi": float(ci[1]),
        "k_jsbsim_verdict": verdict,
        "saturated_share": float(attrs.get("saturated_share", math.nan)),
        "saturation_amplitude_deg": float(attrs.get("saturation_amplitude_deg", math.nan)),
        "max_abs_beta_deg": float(np.nanmax(np.abs(beta))) if beta.size else math.nan,
        "diverged": bool(attrs.get("diverged", False)),
        "alpha_trim_deg": alpha_c,
        "sim_time_s": sim_time_s,
    }
    row[PENDING] = {
        "vehicle": spec["vehicle"],
        "cg_offset_m": float(spec["cg_offset_m"]),
        "altitude_m": spec["altitude_m"],
        "mach": spec["mach"],
        "alpha_deg": alpha_c,
        "fluctuation": _fluctuation(spec),
        "assumptions": spec["assumptions"],
        "tau_s": attrs.get("tau_s"),
        "alpha_trim_deg": attrs.get("alpha_trim_deg"),
        "elevator_trim_deg": attrs.get("elevator_trim_deg"),
        "attrs": {k: attrs.get(k) for k in ("diverged", "saturated_share", "beta_bounded")},
        "notes": notes,
        "warnings": {f"{w.category.__name__}: {w.message}" for w in caught},
    }
    if spec.get("save_history"):
        row["history"] = df
    return row


def predict_rows(rows: list[dict], cache: dict) -> list[BaseException | None]:
    """Add the reduced-model predictions to rows of ``evaluate(..., predict=False)``, in place.

    The predictions of all the rows of one vehicle (and CG offset) come from one
    :func:`hsv_jsbsim.jsbsim.predictions.predicted_growth_batch` call; each row's numbers are
    those of that row predicted alone, bit for bit (``tests/test_predictions_batch.py``), so a
    study's rows do not depend on which runs were predicted together.  Adds ``k_mathieu``,
    ``k_lateral``, ``k_lateral_unforced``, the mechanisms, ``resonance_bounded`` and ``note``
    (the run's notes, the lateral model's when it has no k, the warnings of the run and of its
    predictions), updates a saved history's ``attrs`` with the mechanisms, and removes
    :data:`PENDING`.  Returns, per row, None or the exception its prediction raised (that row is
    left as it was): when a batch raises or warns, its rows are predicted one by one, so that
    an error or a warning belongs to its own run.
    """
    errors: list[BaseException | None] = [None] * len(rows)
    groups: dict[tuple, list[int]] = {}
    for i, row in enumerate(rows):
        p = row[PENDING]
        groups.setdefault((p["vehicle"], p["cg_offset_m"]), []).append(i)
    for (name, cg), idx in groups.items():
        vehicle = _vehicle(name, cg, cache)
        preds = None
        if len(idx) > 1:
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    preds = _predict(vehicle, [rows[i][PENDING] for i in idx])
                if caught:
                    preds = None  # warnings must go to their own runs' notes
            except Exception:  # noqa: BLE001 - the runs one by one tell whose it is
                preds = None
        if preds is not None:
            for i, pred in zip(idx, preds, strict=True):
                _apply(rows[i], pred, set())
            continue
        for i in idx:
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    pred = _predict(vehicle, [rows[i][PENDING]])[0]
            except Exception as exc:  # noqa: BLE001 - returned: the caller records the run's failure
                errors[i] = exc
                continue
            _apply(rows[i], pred, {f"{w.category.__name__}: {w.message}" for w in caught})
    return errors


def _predict(vehicle, pending: list[dict]) -> list[dict]:
    from hsv_jsbsim.jsbsim.predictions import predicted_growth_batch

    return predicted_growth_batch(
        vehicle,
        [p["altitude_m"] for p in pending],
        [p["mach"] for p in pending],
        [p["alpha_deg"] for p in pending],
        [p["fluctuation"] for p in pending],
        [p["assumptions"] for p in pending],
        [p["tau_s"] for p in pending],
        alpha_trim_deg=[p["alpha_trim_deg"] for p in pending],
        elevator_trim_deg=[p["elevator_trim_deg"] for p in pending],
    )


def _apply(row: dict, pred: dict, prediction_warnings: set) -> None:
    """Fill ``row`` from its prediction ``pred`` (see :func:`predict_rows`)."""
    from hsv_jsbsim.jsbsim.predictions import run_mechanism_attrs

    p = row.pop(PENDING)
    notes = list(p["notes"])
    if pred["k_lateral"] is None:
        notes.append(f"k_lateral NaN: {pred['lateral_note']}")
    notes += sorted(p["warnings"] | prediction_warnings)
    mech = run_mechanism_attrs(p["attrs"], pred)
    if "history" in row:
        row["history"].attrs.update(mech)
    row["k_mathieu"] = math.nan if pred["k_mathieu"] is None else float(pred["k_mathieu"])
    row["k_lateral"] = math.nan if pred["k_lateral"] is None else float(pred["k_lateral"])
    row["k_lateral_unforced"] = float(pred["k_lateral_unforced"])
    row["mechanism"] = mech["mechanism"]
    row["mechanism_linear"] = mech["mechanism_linear"]
    row["mechanism_paper"] = mech["mechanism_paper"]
    row["resonance_bounded"] = mech["resonance_bounded"]
    row["note"] = "; ".join(notes)


def warm_predictions(spec: dict, cache: dict) -> None:
    """Build what the predictions of ``spec``'s runs keep between calls (the vehicle, the aircraft
    tables' aerodynamics and, for ``"full"``, the SAS gain schedule: seconds, once per process)
    by predicting its nominal condition; nothing is stored, and an error is left to the runs."""
    from hsv_jsbsim.jsbsim.predictions import predicted_growth_batch

    try:
        vehicle = _vehicle(spec["vehicle"], float(spec["cg_offset_m"]), cache)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            predicted_growth_batch(
                vehicle, [spec["altitude_m"]], [spec["mach"]], [spec["alpha_deg"]], [_fluctuation(spec)],
                spec["assumptions"], alpha_trim_deg=[spec["alpha_deg"]], elevator_trim_deg=[0.0],
            )  # fmt: skip
    except Exception:
        logging.getLogger(__name__).debug("warming the predictions failed", exc_info=True)


# ============================================================================ in a Dask worker
_LOCAL = threading.local()


def worker_cache() -> dict:
    """Objects kept between runs in this worker thread (vehicles, aircraft, the FDM pool)."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    return cache


def run_without_predictions(spec: dict) -> dict:
    """:func:`hsv_jsbsim.batch.runner.run_one` without the reduced-model predictions: the Dask
    task of a study (its client adds them, for all the runs of a part at once,
    :func:`predict_rows`); ``wall_time_s`` is the JSBSim run and its growth fit."""
    t0 = time.perf_counter()
    row = evaluate(spec, worker_cache(), predict=False)
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def worker_address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:  # noqa: BLE001 - not inside a Dask worker (distributed raises ValueError, older releases others)
        return f"pid:{os.getpid()}"


def run_on_worker(run_fn, spec: dict) -> dict:
    """The Dask task: ``run_fn(spec)`` plus the worker's address.

    An :class:`InputError` (a condition the physics refuses, e.g. one the glider cannot be
    trimmed at) is deterministic, so it is returned as the run's error at once instead of
    being retried; any other exception propagates and Dask retries the run.
    """
    try:
        row = run_fn(spec)
    except InputError as exc:
        row = failed_row(exc)
    row["worker"] = worker_address()
    return row


def worker_info() -> dict:
    """Run on every worker before the study: the package version and source fingerprint.
    Unpickling this function imports this module, and with it every module a run needs, so
    a run's wall time is the run's."""
    return {"version": __version__, "code": code_fingerprint(), "pid": os.getpid()}


def failed_row(exc: BaseException) -> dict:
    """The output of a run that failed with ``exc``: NaN results and the error text."""
    text = f"{type(exc).__name__}: {exc}".strip()
    return {
        "k_jsbsim": math.nan,
        "k_mathieu": math.nan,
        "k_lateral": math.nan,
        "k_jsbsim_ci_lo": math.nan,
        "k_jsbsim_ci_hi": math.nan,
        "k_jsbsim_verdict": "",
        "k_lateral_unforced": math.nan,
        "mechanism": "",
        "mechanism_linear": "",
        "mechanism_paper": "",
        "saturated_share": math.nan,
        "saturation_amplitude_deg": math.nan,
        "resonance_bounded": None,
        "max_abs_beta_deg": math.nan,
        "alpha_trim_deg": math.nan,
        "diverged": None,
        "error": text,
        "note": "",
        "wall_time_s": math.nan,
        "sim_time_s": math.nan,
        "worker": "",
    }


# ============================================================================ one simulate call
def simulate_task(vehicle, kwargs: dict):
    """One :func:`hsv_jsbsim.jsbsim.simulation.simulate` of ``vehicle`` with ``kwargs`` in this
    worker (the Dask task of ``hsv reproduce``'s JSBSim runs): :func:`simulate_pooled` with this
    worker thread's cache."""
    return simulate_pooled(vehicle, kwargs, worker_cache())


def simulate_pooled(vehicle, kwargs: dict, cache: dict):
    """``simulate(vehicle, **kwargs)`` with the aircraft resolved once per ``cache`` (per vehicle
    object) and the FDM from the cache's pool: the same history, bit for bit, as a plain
    ``simulate(vehicle, **kwargs)`` on a freshly loaded FDM (:mod:`hsv_jsbsim.jsbsim.fdm`)."""
    ref = _aircraft(vehicle, "full", cache)
    return simulation.simulate(vehicle, **kwargs, root_dir=ref.root_dir, fdm_pool=_fdm_pool(cache))
