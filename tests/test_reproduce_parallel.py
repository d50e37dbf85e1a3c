"""``hsv reproduce`` on one shared local Dask cluster (issue 17): stage 5's JSBSim runs fly in
parallel on its workers and stage 6's Monte Carlo uses the same cluster, with the numbers of the
runs flown one after another, ``==`` (the bitwise determinism of issue 16).

The reference is the stage as it was before: a plain ``simulate`` per case on a freshly loaded
FDM and ``predicted_growth`` per run, in this process.  The cluster is real (``distributed``
worker processes on 127.0.0.1), started once for the module and closed in a ``finally``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.batch.cluster import SharedCluster, simulate_many
from hsv_jsbsim.batch.runner import load_results, run_study
from hsv_jsbsim.batch.study import load_study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.predictions import predicted_growth
from hsv_jsbsim.jsbsim.simulation import simulate
from hsv_jsbsim.prms import levels
from hsv_jsbsim.report.document import Context
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.stages import jsbsim as stage5
from hsv_jsbsim.vehicle.geometry import default_vehicle

#: the study's columns that record the machine, not the run
NOT_REPRODUCIBLE = ["wall_time_s", "sim_time_s", "worker"]


@pytest.fixture(scope="module")
def cluster():
    cl = SharedCluster(2, progress=False).start()
    try:
        yield cl
    finally:
        cl.close()


def assert_histories_equal(a: pd.DataFrame, b: pd.DataFrame, what) -> None:
    """Every column ``==`` (NaN where NaN) and every attr equal (NaN where NaN)."""
    assert list(a.columns) == list(b.columns), what
    for c in a.columns:
        assert np.array_equal(a[c].to_numpy(), b[c].to_numpy(), equal_nan=a[c].dtype.kind == "f"), (what, c)
    assert set(a.attrs) == set(b.attrs), what
    for k, v in a.attrs.items():
        w = b.attrs[k]
        same = v == w or (isinstance(v, float) and np.isnan(v) and np.isnan(w))
        if isinstance(same, np.ndarray):
            same = np.array_equal(v, w, equal_nan=True)
        assert same, (what, k, v, w)


def _sequential_stage5(vehicle, quick: bool):
    """Stage 5 as it was before issue 17: each case flown here on a fresh FDM, predicted alone."""
    paper = paper_numbers()
    alt, mach = paper.altitudes_m[0], paper.mach
    mc = levels.mathieu_coefficients(vehicle, mach, alt, 0.0)
    duration = 6.0 if quick else 20.0
    rows, histories = [], []
    for (label, fl, dt, beta0), assumptions in [
        (case, asm) for case in stage5._jsbsim_cases(float(mc.a), float(mc.b)) for asm in ("paper", "full")
    ]:
        limit = {"beta_limit_deg": stage5.GROWING_BETA_LIMIT_DEG} if beta0 == stage5.GROWING_BETA0_DEG else {}
        df = simulate(
            vehicle, alt, mach, alpha_deg=0.0, beta0_deg=beta0, **limit, duration_s=duration, dt_s=dt,
            fluctuation=fl, seed=1, assumptions=assumptions,
        )  # fmt: skip
        pred = predicted_growth(
            vehicle, alt, mach, 0.0, fluctuation=fl, assumptions=assumptions, tau_s=df.attrs.get("tau_s"),
            alpha_trim_deg=df.attrs.get("alpha_trim_deg"), elevator_trim_deg=df.attrs.get("elevator_trim_deg"),
        )  # fmt: skip
        at = df.attrs
        rows.append(
            dict(
                case=label,
                assumptions=assumptions,
                **stage5.jsbsim_growth(df),
                k_mathieu=np.nan if pred["k_mathieu"] is None else float(pred["k_mathieu"]),
                k_lateral=np.nan if pred["k_lateral"] is None else float(pred["k_lateral"]),
                max_abs_beta_deg=float(np.nanmax(np.abs(df["beta_deg"].to_numpy()))),
                diverged=bool(at.get("diverged", False)),
                altitude_drift_m=float(at.get("altitude_drift_m", np.nan)),
                mach_drift=float(at.get("mach_drift", np.nan)),
            )
        )
        histories.append(df)
    return pd.DataFrame(rows), histories


@pytest.mark.slow
def test_stage_5_in_parallel_equals_the_runs_one_after_another(cluster, tmp_path, monkeypatch):
    """The stage on the shared cluster: every history and every number of its table ``==`` the
    runs flown one after another here, each on a freshly loaded FDM and predicted alone."""
    vehicle = default_vehicle()
    flown = {}

    def spy(v, jobs, cl, **kw):
        flown["jobs"], flown["dfs"], flown["cluster"] = jobs, simulate_many(v, jobs, cl, **kw), cl
        return flown["dfs"]

    monkeypatch.setattr(stage5, "simulate_many", spy)
    ctx = Context(out_dir=tmp_path, quick=True, vehicle=vehicle, progress=False, cluster=cluster)
    stage5.stage_jsbsim(ctx)
    assert flown["cluster"] is cluster and len(flown["dfs"]) == 14
    frame_s, histories_s = _sequential_stage5(vehicle, quick=True)
    for i, (a, b) in enumerate(zip(flown["dfs"], histories_s, strict=True)):
        assert_histories_equal(a, b, flown["jobs"][i])
    pd.testing.assert_frame_equal(ctx.results["jsbsim"], frame_s, check_exact=True)


@pytest.mark.slow
def test_the_runs_spread_over_the_workers_and_order_does_not_matter(cluster):
    """simulate_many sends the longest run first; with and without the cluster the same
    histories, in the jobs' order; and the work went to both workers."""
    vehicle = default_vehicle()
    jobs = [
        dict(altitude_m=20000.0, mach=10.0, duration_s=1.0, dt_s=dt, fluctuation=fl, seed=1, assumptions=asm)
        for dt, fl, asm in (
            (0.001, None, "paper"),
            (0.00025, {"model": "sine", "freq_hz": 100.0, "scale": 1.0}, "full"),
            (0.001, {"model": "broadband", "scale": 1.0}, "full"),
            (0.002, {"model": "sine", "freq_hz": 1.0, "scale": 5.0}, "paper"),
        )
    ]
    seen = []
    par = simulate_many(vehicle, jobs, cluster, update=lambda d, n: seen.append((d, n)))
    seq = simulate_many(vehicle, jobs, None)
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    for job, a, b in zip(jobs, par, seq, strict=True):
        assert_histories_equal(a, b, job)
    client = cluster.client()
    assert len(client.nthreads()) == 2


@pytest.mark.slow
def test_a_study_on_the_shared_cluster_equals_one_on_its_own(cluster, tmp_path):
    """run_study(client=...) on the shared cluster: the same rows as on a cluster of its own,
    and the shared cluster is still up afterwards (the study does not close it)."""
    text = """
[study]
name = "shared"
seed = 5
plan = "grid"
retries = 0
[simulation]
duration_s = 2.0
dt_s = 0.002
assumptions = "full"
[nominal]
fluctuation = "sine"
freq_hz = 2.0
[dispersions]
mach = [7.0, 9.0]
altitude_m = [20000.0, 30000.0]
[outputs]
part_rows = 3
"""
    study = load_study(text)
    client = cluster.client()
    shared = run_study(study, tmp_path / "shared", client=client, progress=False)
    assert shared.n_done == 4 and shared.n_failed == 0
    assert len(client.nthreads()) == 2  # still up
    run_study(study, tmp_path / "own", workers=1, progress=False)
    a = load_results(tmp_path / "shared").drop(columns=NOT_REPRODUCIBLE)
    b = load_results(tmp_path / "own").drop(columns=NOT_REPRODUCIBLE)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    with pytest.raises(InputError, match="not both"):
        run_study(study, tmp_path / "x", client=client, workers=2, progress=False)


def test_workers_must_be_a_positive_integer(tmp_path, capsys):
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match="--workers must be a positive integer"):
            SharedCluster(bad)
    assert cli.main(["reproduce", "--quick", "--workers", "0", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == ["hsv: error: --workers must be a positive integer, got 0"], err
    assert not (tmp_path / "r").exists()  # refused before the folder is made


@pytest.mark.slow
def test_the_schedule_designed_on_a_worker_is_the_local_one(cluster):
    """``hsv reproduce`` designs the SAS gain schedule in a worker while its first stages run
    (``report.reproduce._schedule_on_worker``) and keeps it as this process's
    ``schedule_for``: identical to the design made here, every variable ``array_equal``."""
    import xarray as xr

    from hsv_jsbsim.report import reproduce as rep
    from hsv_jsbsim.stability import schedule

    v = default_vehicle()
    local = schedule.design_schedule(v)
    saved = dict(schedule._SCHEDULE_CACHE)
    schedule._SCHEDULE_CACHE.clear()
    try:
        rep._schedule_on_worker(cluster, v)
        assert len(schedule._SCHEDULE_CACHE) == 1
        (remote,) = schedule._SCHEDULE_CACHE.values()
        assert schedule.schedule_for(v) is remote  # what the predictions use now
        xr.testing.assert_identical(remote, local)
        for k in local.data_vars:
            assert np.array_equal(remote[k].values, local[k].values), k
    finally:
        schedule._SCHEDULE_CACHE.clear()
        schedule._SCHEDULE_CACHE.update(saved)
