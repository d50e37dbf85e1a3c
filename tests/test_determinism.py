"""Bitwise determinism of JSBSim runs and Monte Carlo studies (issue 16, item 1).

A run's numbers depend only on its inputs and seed, bit for bit: whether its FDM was loaded for it
or reused from a worker's pool after other runs (a diverged one among them), in whatever order
the runs came, on one worker or two, on a local cluster or on an external ``dask scheduler`` with
``dask worker`` processes, uninterrupted or killed with SIGKILL and resumed.  Every comparison
here is ``==`` on every numeric column (NaN where NaN) and on every other column, except the
three that record the machine (``wall_time_s``, ``sim_time_s``, ``worker``).

The reference for "fresh" is a run on an FDM loaded for it alone; the old code (an FDM pool that
restored properties and called ``reset_to_initial_conditions``) failed these tests by 1e-13 to
1e-8 (k_jsbsim of the smoke study: 7e-9 log10/s between one and two workers), because JSBSim's
initial-condition setters keep the round-off wind of the initial condition set before.
"""

from __future__ import annotations

import contextlib
import math
import random
import signal
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hsv_jsbsim.batch import runner as mc
from hsv_jsbsim.batch import worker
from hsv_jsbsim.batch.study import load_study
from hsv_jsbsim.jsbsim.fdm import FDMPool, load, reset_state, set_initial_conditions, set_integrators
from hsv_jsbsim.jsbsim.simulation import resolve_aircraft, simulate

#: columns that record the machine, not the run
NOT_REPRODUCIBLE = ["wall_time_s", "sim_time_s", "worker"]


#: The 0.1 vehicle (preset): its fixed-gain SAS lets some of these runs diverge and two not trim,
#: which the determinism checks need (every run of the default's scheduled SAS decays).
VEHICLE = "htv2_like_low_fins"


def catalog(fdm) -> dict:
    """Every readable property of ``fdm`` and its value."""
    out = {}
    for line in fdm.query_property_catalog("").splitlines():
        name = line.strip().rsplit(" (", 1)[0]
        with contextlib.suppress(Exception):  # write-only properties
            out[name] = fdm[name]
    return out


def differing(a: dict, b: dict) -> list[str]:
    """Names whose values are not bitwise equal (NaN equals NaN)."""
    out = [k for k in a if not (a[k] == b.get(k) or (math.isnan(a[k]) and math.isnan(b.get(k, 0.0))))]
    return out + sorted(set(b) - set(a))


def assert_runs_equal(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Two time histories equal bit for bit, and so are their numeric attrs."""
    assert list(a.columns) == list(b.columns)
    bad = [c for c in a.columns if not np.array_equal(a[c].to_numpy(), b[c].to_numpy(), equal_nan=True)]
    assert not bad, bad
    for k, v in a.attrs.items():
        if isinstance(v, float):
            assert v == b.attrs[k] or (math.isnan(v) and math.isnan(b.attrs[k])), k


def assert_frames_equal(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Two results tables equal: ``==`` on every numeric column (NaN where NaN) and on the
    others, the machine columns dropped."""
    a = a.drop(columns=NOT_REPRODUCIBLE, errors="ignore").reset_index(drop=True)
    b = b.drop(columns=NOT_REPRODUCIBLE, errors="ignore").reset_index(drop=True)
    assert list(a.columns) == list(b.columns)
    assert a["run_id"].tolist() == b["run_id"].tolist()
    bad = []
    for c in a.columns:
        x, y = a[c], b[c]
        if x.dtype.kind == "f":
            same = np.array_equal(x.to_numpy(), y.to_numpy(), equal_nan=True)
        else:
            same = [None if pd.isna(v) else v for v in x] == [None if pd.isna(v) else v for v in y]
        if not same:
            bad.append(c)
    assert not bad, {c: (a[c].tolist(), b[c].tolist()) for c in bad}


# ============================================================================ the FDM
@pytest.mark.slow
def test_initial_conditions_do_not_depend_on_what_was_set_before():
    """JSBSim's IC setters keep the wind, the airspeed direction, the Euler angles and the kind
    of speed/altitude/latitude set last: set_initial_conditions starts from the canonical IC, so
    after it every property (the IC's own wind, body velocities ... included) is bitwise that of
    an FDM that never had another IC."""
    ref = resolve_aircraft(VEHICLE)
    clean, dirty = load(ref), load(ref)
    for fdm in (clean, dirty):
        reset_state(fdm)
        fdm.set_dt(0.002)
        set_integrators(fdm)
    for name, value in (
        ("ic/h-agl-ft", 40000.0),
        ("ic/vc-kts", 350.0),
        ("ic/lat-gc-deg", 37.0),
        ("ic/long-gc-deg", -122.0),
        ("ic/psi-true-deg", 10.0),
        ("ic/phi-deg", 20.0),
        ("ic/vw-mag-fps", 40.0),
        ("ic/vw-dir-deg", 123.0),
        ("ic/roc-fpm", 500.0),
        ("ic/alpha-deg", 3.0),
        ("ic/r-rad_sec", 0.1),
    ):
        dirty[name] = value
    assert abs(dirty["ic/vw-north-fps"]) > 1.0  # a real wind is in the dirty IC now
    for fdm in (clean, dirty):
        set_initial_conditions(fdm, 25000.0, 8.0, 2.0, 1.0, -0.001, phi_deg=0.5, p_rad_s=0.01, r_rad_s=-0.02)
    a, b = catalog(clean), catalog(dirty)
    assert len(a) > 500
    assert differing(a, b) == []
    # what wind is left is the setters' own round-off (the same every time), not the 40 ft/s
    assert max(abs(a[f"ic/vw-{c}-fps"]) for c in ("north", "east", "down")) < 1e-9


@pytest.mark.slow
def test_a_reused_fdm_is_reset_to_the_state_of_a_fresh_one():
    """After a pooled FDM flew a diverging run, its reset and a set of initial conditions leave
    every property as on a freshly loaded FDM, and so do 200 steps after it."""
    ref = resolve_aircraft(VEHICLE)
    pool = FDMPool()
    d = simulate(
        VEHICLE,
        20000.0,
        10.0,
        duration_s=3.0,
        dt_s=0.002,
        beta0_deg=5.0,
        fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 500.0},
        fdm_pool=pool,
    )
    assert d.attrs["diverged"]
    reused, _ = pool.acquire(ref)
    fresh = load(ref)
    reset_state(fresh)
    for fdm in (fresh, reused):
        fdm.set_dt(0.002)
        set_integrators(fdm)
        set_initial_conditions(fdm, 30000.0, 7.0, 3.0, 0.5, -0.002)
    assert differing(catalog(fresh), catalog(reused)) == []
    for fdm in (fresh, reused):
        for _ in range(200):
            fdm.run()
    assert differing(catalog(fresh), catalog(reused)) == []


@pytest.mark.slow
def test_a_run_on_a_pooled_fdm_equals_one_on_a_fresh_fdm_bit_for_bit():
    """simulate with an FDMPool that flew other conditions, the paper's assumptions and a
    diverging run first gives the run of a freshly loaded FDM, every column and attr."""
    kw = dict(duration_s=3.0, dt_s=0.002, fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 1.0})
    pool = FDMPool()
    simulate(VEHICLE, 20000.0, 10.0, fdm_pool=pool, **kw)
    simulate(VEHICLE, 30000.0, 6.0, fdm_pool=pool, assumptions="paper", **kw)
    simulate(
        VEHICLE,
        20000.0,
        10.0,
        fdm_pool=pool,
        **{**kw, "fluctuation": {"model": "sine", "freq_hz": 1.0, "scale": 500.0}},
    )
    for cond, mode in (((25000.0, 8.0), "full"), ((20000.0, 9.0), "paper")):
        assert_runs_equal(
            simulate(VEHICLE, *cond, assumptions=mode, **kw),
            simulate(VEHICLE, *cond, assumptions=mode, fdm_pool=pool, **kw),
        )


# ============================================================================ whole studies
# Twelve real runs under the full 6-DOF physics (the SAS on, trimmed by JSBSim): stable ones,
# diverging ones (prms_scale 300), and two the glider cannot be trimmed at (40 km, Mach 6:
# stored with their error and NaN).  Parts of 2 rows, so that a SIGKILL lands between parts.
DET_STUDY = f"""
[study]
name = "determinism"
vehicle = "{VEHICLE}"
seed = 16
plan = "grid"
retries = 0
[simulation]
duration_s = 3.0
dt_s = 0.002
assumptions = "full"
[nominal]
alpha_deg = 0.0
fluctuation = "sine"
freq_hz = 2.0
beta0_deg = 1.0
[dispersions]
altitude_m = [20000.0, 30000.0, 40000.0]
mach = [6.0, 10.0]
prms_scale = [1.0, 300.0]
[outputs]
part_rows = 2
flush_interval_s = 0.5
"""
N_DET = 12


def _stored(study, rows, out: Path) -> pd.DataFrame:
    """``rows`` written to a results folder and read back (the store's column types)."""
    from hsv_jsbsim.batch.store import ResultStore

    store = ResultStore.create(out, study)
    try:
        store.write_rows(rows)
    finally:
        store.close()
    return mc.load_results(out)


def _row(spec: dict, cache: dict) -> dict:
    """What a worker stores for ``spec`` (runner._run_on_worker), with ``cache`` as its cache."""
    try:
        out = worker.evaluate(spec, cache)
    except mc.InputError as exc:
        out = mc._failed_row(exc)
    return mc._complete_row(spec, out)


@pytest.fixture(scope="module")
def det_study(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("det") / "det.toml"
    path.write_text(DET_STUDY)
    return path


@pytest.fixture(scope="module")
def fresh(det_study, tmp_path_factory) -> pd.DataFrame:
    """Every run on an FDM loaded for it alone (a new worker cache per run), in this process."""
    study = load_study(det_study)
    rows = [_row(spec, {}) for spec in study.specs()]
    df = _stored(study, rows, tmp_path_factory.mktemp("fresh") / "out")
    assert len(df) == N_DET
    assert (df["error"] != "").sum() == 2 and df["k_jsbsim"].isna().sum() == 2  # the untrimmable pair
    assert df["diverged"].eq(True).sum() >= 3 and df["diverged"].eq(False).sum() >= 3
    return df


@pytest.mark.slow
def test_runs_are_the_same_fresh_or_pooled_in_any_order(det_study, fresh, tmp_path):
    """One worker cache (one FDM pool) for all runs, in two shuffled orders: each run equals its
    fresh-FDM run bit for bit, whatever ran before it on that FDM."""
    study = load_study(det_study)
    specs = study.specs()
    for k, seed in enumerate((1, 2)):
        order = list(specs)
        random.Random(seed).shuffle(order)
        cache: dict = {}
        rows = [_row(spec, cache) for spec in order]
        assert_frames_equal(_stored(study, rows, tmp_path / f"pooled{k}"), fresh)


@pytest.mark.slow
def test_a_study_is_the_same_on_1_or_2_workers_local_or_external_killed_or_not(det_study, fresh, tmp_path):
    """``hsv mc run`` four ways, each compared with the fresh-FDM runs with ``==``: a local
    cluster of 1 worker, of 2 workers, an external ``dask scheduler`` with two ``dask worker``
    processes, and a local run killed with SIGKILL after its first parts, then resumed."""
    from test_montecarlo import DaskCluster, _hsv, _stop, _stored_ids, _wait_parts

    def run(*args, out):
        res = subprocess.run(
            _hsv("run", str(det_study), "--out", str(out), "--no-progress", *args),
            capture_output=True,
            text=True,
            timeout=600,
            start_new_session=True,
        )
        assert res.returncode == 0, res.stderr
        return mc.load_results(out)

    ways = {
        "1 worker": run("--workers", "1", out=tmp_path / "w1"),
        "2 workers": run("--workers", "2", out=tmp_path / "w2"),
    }
    with DaskCluster(tmp_path) as cluster:
        ways["external"] = run("--scheduler", cluster.address, out=tmp_path / "ext")
        assert ways["external"]["worker"].nunique() == 2
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        _hsv("run", str(det_study), "--out", str(killed), "--workers", "2", "--no-progress"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        _wait_parts(killed, proc, 2)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        _stop(proc)
    partial = _stored_ids(killed)
    assert 2 <= len(partial) < N_DET, "the kill came too late to test anything"
    ways["killed and resumed"] = run("--workers", "2", "--resume", out=killed)
    assert sorted(_stored_ids(killed)) == list(range(N_DET))
    for name, df in ways.items():
        try:
            assert_frames_equal(df, fresh)
        except AssertionError as exc:
            raise AssertionError(f"{name}: {exc}") from None
