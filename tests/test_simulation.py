"""JSBSim runs of the default vehicle (hsv_jsbsim.jsbsim.simulation) against independent predictions.

The reference growth rates come from hsv_jsbsim.stability.mathieu (Floquet exponent of the 1-DOF Mathieu
equation beta'' + (a + s b sin(2 pi f t)) beta = 0 with a, b of
fluctuation.mathieu_coefficients): a different model solved by a different code, not JSBSim.
Runs are short (<= 12 s simulated at dt 1 ms).
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hsv_jsbsim import earth
from hsv_jsbsim.aero.atmosphere import EARTH_RADIUS_M, G0
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import RESOURCE_ROOT
from hsv_jsbsim.jsbsim.aircraft import SAS_PROPS
from hsv_jsbsim.jsbsim.fdm import arc_pitch_rate, load, set_initial_conditions, set_integrators
from hsv_jsbsim.jsbsim.predictions import predicted_growth, table_mathieu_a
from hsv_jsbsim.jsbsim.simulation import (
    COLUMNS,
    aircraft_envelope,
    engage_fcs_pitch_hold,
    load_history,
    resolve_aircraft,
    run_script,
    save_history,
    simulate,
)
from hsv_jsbsim.jsbsim.trim import trim_full
from hsv_jsbsim.prms.levels import mathieu_coefficients
from hsv_jsbsim.stability import growth, mathieu
from hsv_jsbsim.stability.sas import PITCH_SAS_OMEGA_RAD_S as W
from hsv_jsbsim.stability.sas import PITCH_SAS_ZETA as Z
from hsv_jsbsim.stability.sas import pitch_sas_gains
from hsv_jsbsim.units import FT_M
from hsv_jsbsim.vehicle.geometry import default_vehicle

ALT, MACH, FREQ = 20000.0, 10.0, 1.0


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("HSV_JSBSIM_CACHE", str(tmp_path_factory.mktemp("hsv_cache")))
    yield
    mp.undo()


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def coeffs(vehicle):
    return mathieu_coefficients(vehicle, MACH, ALT, 0.0)


@pytest.fixture(scope="module")
def tongue_scale(coeffs):
    """The smallest scale (on a 0.05 grid) whose Mathieu k at 1 Hz is at least 0.2 log10/s:
    inside the instability tongue nearest to the vehicle's a, away from its edge (where k is
    most sensitive to a)."""
    a, b = float(coeffs.a), float(coeffs.b)
    scales = np.arange(0.05, 200.0, 0.05)
    k = np.asarray(mathieu.growth_rate(a, scales * b, FREQ), dtype=float)
    idx = np.flatnonzero(k >= 0.2)
    assert idx.size, "no instability tongue within scale 200"
    return float(scales[idx[0]])


@pytest.mark.slow
def test_history_columns_and_stable_baseline(vehicle):
    # paper assumptions, parametric sine at 1 Hz with scale 0: a pure undamped oscillation, so k
    # must be 0 (no spurious growth from the integrator, the injection or trim drift)
    df = simulate(
        vehicle,
        ALT,
        MACH,
        alpha_deg=0.0,
        beta0_deg=1.0,
        duration_s=20.0,
        dt_s=0.001,
        fluctuation={"model": "sine", "freq_hz": FREQ, "scale": 0.0},
        assumptions="paper",
    )
    assert tuple(df.columns) == COLUMNS
    assert df["time_s"].iloc[0] == 0.0 and df["time_s"].iloc[-1] == pytest.approx(20.0, abs=0.011)
    assert df["beta_deg"].iloc[0] == pytest.approx(1.0, abs=1e-9)
    a = df.attrs
    assert not a["diverged"]
    assert abs(a["k_log10_per_s"]) < 0.002
    assert a["k_method"] == "stroboscopic" and not a["k_too_short"]
    # the paper mode holds the flight condition
    assert abs(a["altitude_drift_m"]) < 1.0 and abs(a["mach_drift"]) < 1e-3
    assert a["alpha_max_dev_deg"] < 0.01
    assert np.all(df["N_injected_Nm"] == 0.0)
    # the oscillation is at the Mathieu natural frequency sqrt(a)/(2 pi) of fluctuation.py
    beta = df["beta_deg"].to_numpy()
    crossings = np.count_nonzero(np.signbit(beta[1:]) != np.signbit(beta[:-1]))
    f_run = crossings / 2.0 / (df["time_s"].iloc[-1] - df["time_s"].iloc[0])
    f_ref = float(np.sqrt(mathieu_coefficients(vehicle, MACH, ALT, 0.0).a) / (2 * np.pi))
    assert f_run == pytest.approx(f_ref, rel=0.03)


def _table_a(vehicle, coeffs):
    """The a that the JSBSim aircraft flies for |beta| below its first beta breakpoint beta_1,
    measured on JSBSim itself: its yaw moment at beta = +-beta_1/2 (every SAS loop off, no rates)
    gives the Cn_beta its tables interpolate (the secant over [0, beta_1], not the derivative at
    0 that mathieu_coefficients takes: they differ by 2 % for beta_1 = 1 deg, Cn(beta) of this
    vehicle stiffens with beta); a scales with it.  predictions.table_mathieu_a must agree."""
    ref = resolve_aircraft(vehicle, "paper")
    beta1 = min(b for b in aircraft_envelope(ref.xml_path)["beta_breakpoints_deg"] if b > 0)
    fdm = load(ref)
    for prop in SAS_PROPS.values():
        if prop.endswith("-on"):
            fdm[prop] = 0.0
    cn = []
    for beta in (0.5 * beta1, -0.5 * beta1):
        set_initial_conditions(fdm, ALT, MACH, 0.0, beta, 0.0)
        cn.append(fdm["moments/n-aero-lbsft"] / (fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"] * fdm["metrics/bw-ft"]))
    cn_beta_jsbsim = (cn[0] - cn[1]) / math.radians(beta1)
    a_table = float(coeffs.a) * cn_beta_jsbsim / float(coeffs.Cn_beta)
    assert table_mathieu_a(vehicle, ref.xml_path, MACH, ALT, 0.0) == pytest.approx(a_table, rel=1e-6)
    return a_table, beta1


@pytest.mark.slow
def test_paper_mode_reproduces_the_mathieu_growth_rate_in_a_tongue(vehicle, coeffs):
    a_table, beta1 = _table_a(vehicle, coeffs)
    assert a_table == pytest.approx(float(coeffs.a), rel=0.03)
    b = float(coeffs.b)
    # the scale into the tongue for the aircraft's a (same criterion as tongue_scale)
    scales = np.arange(0.05, 200.0, 0.05)
    k_all = np.asarray(mathieu.growth_rate(a_table, scales * b, FREQ), dtype=float)
    tongue_scale = float(scales[np.flatnonzero(k_all >= 0.2)[0]])
    k_ref = float(mathieu.growth_rate(a_table, tongue_scale * b, FREQ))
    df = simulate(
        vehicle,
        ALT,
        MACH,
        alpha_deg=0.0,
        beta0_deg=0.0008,
        duration_s=10.0,
        fluctuation={"model": "sine", "freq_hz": FREQ, "scale": tongue_scale},
        assumptions="paper",
    )
    assert df["beta_deg"].abs().max() < beta1  # stays in the first (linear) interval of the tables
    assert not df.attrs["diverged"]
    assert df.attrs["N_betaf_Nm"] == pytest.approx(float(coeffs.N_betaf), rel=1e-6)
    assert df.attrs["k_log10_per_s"] == pytest.approx(k_ref, rel=0.01)
    # and the injected yaw moment is scale * N_betaf * beta * sin(2 pi f t) (one row per record)
    t = df["time_s"].to_numpy()
    expected = (
        tongue_scale * float(coeffs.N_betaf) * np.radians(df["beta_deg"].to_numpy()) * np.sin(2 * np.pi * FREQ * t)
    )
    np.testing.assert_allclose(df["N_injected_Nm"].to_numpy(), expected, rtol=1e-9, atol=1e-9)


def test_divergence_stops_cleanly(vehicle, coeffs, tongue_scale):
    df = simulate(
        vehicle,
        ALT,
        MACH,
        beta0_deg=0.5,
        duration_s=12.0,
        assumptions="paper",
        fluctuation={"model": "sine", "freq_hz": FREQ, "scale": 3 * tongue_scale},
        beta_limit_deg=3.0,
    )
    a = df.attrs
    assert a["diverged"] and a["diverged_time_s"] < 12.0
    assert abs(df["beta_deg"].iloc[-1]) >= 3.0
    assert (df.abs() < 3.0)["beta_deg"].iloc[:-1].all()
    assert np.isfinite(df.to_numpy()).all()


@pytest.mark.slow
def test_full_mode_is_trimmed_and_reports_drift(vehicle):
    # no sideslip, no fluctuation: the trim (alpha, elevator) and the pitch SAS alone must hold
    # the flight condition (untrimmed, the vehicle falls; without the pitch SAS, the statically
    # unstable vehicle pitches up within a second)
    df = simulate(vehicle, ALT, MACH, alpha_deg=0.0, beta0_deg=0.0, duration_s=3.0, assumptions="full")
    a = df.attrs
    assert abs(a["trim_residual_wdot_m_s2"]) < 1e-6 and abs(a["trim_residual_qdot_rad_s2"]) < 1e-8
    assert abs(a["altitude_drift_m"]) < 2.0 and a["alpha_max_dev_deg"] < 0.01
    assert -0.05 < a["mach_drift"] < 0.0  # drag decelerates the glider
    assert a["pitch_hold"] and a["pitch_sas_k_alpha_deg_per_rad"] > 0
    df = simulate(vehicle, ALT, MACH, alpha_deg=0.0, beta0_deg=0.0, duration_s=3.0, assumptions="full", hold_mach=True)
    assert abs(df.attrs["mach_drift"]) < 1e-3
    # with sideslip and the sine: the run reports drift and k, and stops cleanly if it diverges
    df = simulate(
        vehicle,
        ALT,
        MACH,
        alpha_deg=0.0,
        beta0_deg=0.5,
        duration_s=3.0,
        fluctuation={"model": "sine", "freq_hz": FREQ, "scale": 1.0},
        assumptions="full",
        beta_limit_deg=20.0,
    )
    a = df.attrs
    for key in ("mach_drift", "altitude_drift_m", "alpha_drift_deg", "k_log10_per_s", "elevator_trim_deg", "diverged"):
        assert key in a
    assert np.isfinite(df.to_numpy()).all()
    assert (df["beta_deg"].abs().iloc[:-1] < 20.0).all()


@pytest.mark.slow
def test_broadband_and_multisine_injection(vehicle):
    fl = {"model": "broadband", "tau_s": 0.01, "scale": 5.0}
    d1 = simulate(vehicle, ALT, MACH, beta0_deg=0.2, duration_s=2.0, fluctuation=fl, seed=4, assumptions="paper")
    d2 = simulate(vehicle, ALT, MACH, beta0_deg=0.2, duration_s=2.0, fluctuation=fl, seed=4, assumptions="paper")
    d3 = simulate(vehicle, ALT, MACH, beta0_deg=0.2, duration_s=2.0, fluctuation=fl, seed=5, assumptions="paper")
    np.testing.assert_array_equal(d1["N_injected_Nm"].to_numpy(), d2["N_injected_Nm"].to_numpy())
    assert not np.allclose(d1["N_injected_Nm"].to_numpy(), d3["N_injected_Nm"].to_numpy())
    assert d1.attrs["k_method"] == "norm"
    # multi-sine: the moment is scale * N_betaf * beta * sum_i A_i sin(2 pi f_i t + phase_i)
    fl = {
        "model": "multi-sine",
        "freqs_hz": [1.0, 2.5],
        "amplitudes": [1.0, 0.5],
        "phases_rad": [0.0, 0.7],
        "scale": 3.0,
    }
    dm = simulate(vehicle, ALT, MACH, beta0_deg=0.2, duration_s=2.0, fluctuation=fl, assumptions="paper")
    t = dm["time_s"].to_numpy()[:-1]
    mod = np.sin(2 * np.pi * t) + 0.5 * np.sin(5 * np.pi * t + 0.7)
    expected = 3.0 * dm.attrs["N_betaf_Nm"] * np.radians(dm["beta_deg"].to_numpy()[:-1]) * mod
    np.testing.assert_allclose(dm["N_injected_Nm"].to_numpy()[:-1], expected, rtol=1e-9, atol=1e-9)


def test_save_and_load_round_trip(vehicle, tmp_path):
    df = simulate(
        vehicle,
        ALT,
        MACH,
        beta0_deg=0.3,
        duration_s=1.0,
        assumptions="paper",
        fluctuation={"model": "sine-additive", "freq_hz": 2.0, "scale": 1.0},
    )
    # forced model: the moment does not depend on beta
    t = df["time_s"].to_numpy()
    amp = math.radians(0.3) * df.attrs["N_betaf_Nm"]
    np.testing.assert_allclose(df["N_injected_Nm"].to_numpy(), amp * np.sin(4 * np.pi * t), rtol=1e-9, atol=1e-9)
    for name in ("run.parquet", "run.csv"):
        path = save_history(df, tmp_path / name)
        back = load_history(path)
        np.testing.assert_allclose(back.to_numpy(), df.to_numpy(), rtol=1e-11)
        assert back.attrs["k_log10_per_s"] == pytest.approx(df.attrs["k_log10_per_s"], rel=1e-12, nan_ok=True)
        assert back.attrs["fluctuation"]["model"] == "sine-additive"
    with pytest.raises(InputError, match=r"\.csv or \.parquet"):
        save_history(df, tmp_path / "run.txt")
    assert not (tmp_path / "run.txt").exists()


def test_script_runner(vehicle, tmp_path):
    ref = resolve_aircraft(vehicle, "full")
    scripts = tmp_path / "scripts"
    scripts.mkdir()
    script = scripts / "kick.xml"
    # the committed 20 km yaw-kick script (trimmed start, pitch SAS: the vehicle is statically
    # unstable in pitch), cut to 1 s
    committed = (ref.root_dir / "scripts" / f"{ref.name}_20km_mach10_yaw_kick.xml").read_text()
    assert 'end="20.0"' in committed
    script.write_text(committed.replace('end="20.0"', 'end="1.0"'))
    df = run_script(script, fluctuation={"model": "sine", "freq_hz": 2.0, "scale": 1.0}, root_dir=ref.root_dir)
    assert tuple(df.columns) == COLUMNS
    assert df["time_s"].iloc[-1] == pytest.approx(1.0, abs=0.011)
    assert df["altitude_m"].iloc[0] == pytest.approx(20000.0, abs=1.0)
    with pytest.raises(InputError, match="does not exist"):
        bad = scripts / "bad.xml"
        bad.write_text(
            '<runscript name="x"><use aircraft="no_such_plane" initialize="i"/>'
            '<run start="0" end="1" dt="0.01"/></runscript>'
        )
        run_script(bad, root_dir=ref.root_dir)
    with pytest.raises(InputError, match="no JSBSim script"):
        run_script(tmp_path / "missing.xml")


@pytest.mark.slow
def test_script_runner_records_extra_properties(vehicle, tmp_path):
    """record_properties adds columns after COLUMNS (the commands the script sets, read at the
    recorded rows) and changes nothing else; bad mappings are InputErrors naming the problem."""
    from hsv_jsbsim.jsbsim.simulation import COMMAND_PROPERTIES

    ref = resolve_aircraft(vehicle, "full")
    scripts = tmp_path / "scripts"
    scripts.mkdir()
    script = scripts / "kick.xml"
    committed = (ref.root_dir / "scripts" / f"{ref.name}_50km_mach10_yaw_kick.xml").read_text()
    script.write_text(committed.replace('end="20.0"', 'end="1.5"'))
    fl = {"model": "sine", "freq_hz": 2.0, "scale": 1.0}
    plain = run_script(script, fluctuation=fl, root_dir=ref.root_dir)
    df = run_script(script, fluctuation=fl, root_dir=ref.root_dir, record_properties=COMMAND_PROPERTIES)
    assert tuple(df.columns) == COLUMNS + tuple(COMMAND_PROPERTIES)
    for c in COLUMNS:  # the same run, bit for bit
        np.testing.assert_array_equal(df[c].to_numpy(), plain[c].to_numpy())
    assert df.attrs["recorded_properties"] == COMMAND_PROPERTIES and "recorded_properties" not in plain.attrs
    t = df["time_s"].to_numpy()
    # the script's kick: rudder command 2 deg from 1.0 s to 1.2 s; alpha command 5 deg from the start
    kick = (t > 1.0 + 1e-9) & (t < 1.2 - 1e-9)
    assert np.all(df["rudder_cmd_deg"].to_numpy()[kick] == 2.0)
    assert np.all(df["rudder_cmd_deg"].to_numpy()[(t < 0.99) | (t > 1.21)] == 0.0)
    assert np.all(df["alpha_cmd_deg"].to_numpy()[t > 0.0] == 5.0)
    assert np.all(df["phi_cmd_deg"].to_numpy() == 0.0)
    with pytest.raises(InputError, match="no/such"):
        run_script(script, root_dir=ref.root_dir, record_properties={"x": "no/such"})
    with pytest.raises(InputError, match="already columns"):
        run_script(script, root_dir=ref.root_dir, record_properties={"beta_deg": "aero/beta-deg"})
    with pytest.raises(InputError, match="mapping"):
        run_script(script, root_dir=ref.root_dir, record_properties=["fcs/rudder-cmd-deg"])


def test_coefficient_schedule_is_mathieu_coefficients_at_mach_altitude_and_alpha(vehicle):
    """The injection's schedule: mathieu_coefficients itself at the grid's nodes (bit for bit at
    the condition it was built on), within 0.2 % between them, rebuilt when the condition leaves
    the grid, and alpha clipped inside the facet flow's range."""
    from hsv_jsbsim.jsbsim.loop import CoefficientSchedule

    sched = CoefficientSchedule(vehicle)
    ref = mathieu_coefficients(vehicle, 10.0, 50000.0, 5.0)
    assert sched.at(10.0, 50000.0, 5.0) == (float(ref.N_betaf), float(ref.L_betaf))
    rng = np.random.default_rng(3)
    for a in rng.uniform(4.6, 5.4, 8):  # along alpha (nodes 0.5 deg apart): within 0.15 %
        want = mathieu_coefficients(vehicle, 10.0, 50000.0, a)
        assert sched.at(10.0, 50000.0, a) == pytest.approx((float(want.N_betaf), float(want.L_betaf)), rel=1.5e-3)
    # anywhere in the box: the (Mach, altitude) nodes 5 % and 2 km apart (the pressure's
    # exp(-h/7 km) between nodes: up to 0.9 %) dominate
    for m, h, a in zip(
        rng.uniform(9.6, 10.4, 12), rng.uniform(48500, 51500, 12), rng.uniform(4.6, 5.4, 12), strict=True
    ):
        want = mathieu_coefficients(vehicle, m, h, a)
        assert sched.at(m, h, a) == pytest.approx((float(want.N_betaf), float(want.L_betaf)), rel=1e-2)
    grid = sched.grid
    assert sched.at(10.0, 50000.0, 0.0) == pytest.approx(
        tuple(float(x) for x in (lambda c: (c.N_betaf, c.L_betaf))(mathieu_coefficients(vehicle, 10.0, 50000.0, 0.0))),
        rel=1e-12,
    )
    assert sched.grid is not grid  # rebuilt around alpha 0
    far = sched.at(10.0, 50000.0, 150.0)  # a tumbling vehicle: the clipped alpha
    assert far == sched.at(10.0, 50000.0, CoefficientSchedule.ALPHA_CLIP_DEG)


def test_the_injection_follows_the_angle_of_attack():
    """The 50 km script starts at alpha 0 and the pitch SAS takes it to 5 deg: after the first
    update (1 s) the injected N/L ratio is N_betaf/L_betaf at the run's own alpha (2.7 at 5 deg,
    1.05 at the start's 0 deg; it was frozen at the start's alpha before issue 18)."""
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    v = load_vehicle("htv2_like")
    df = run_script(
        RESOURCE_ROOT / "scripts" / "htv2_like_50km_mach10_yaw_kick.xml",
        fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 1.0},
        duration_s=2.5,
    )
    t = df["time_s"].to_numpy()
    for t_up in (1.0, 2.0):
        i = int(np.argmin(np.abs(t - t_up)))
        row = df.iloc[i]
        mc = mathieu_coefficients(v, row["mach"], row["altitude_m"], row["alpha_deg"])
        want = float(mc.N_betaf) / float(mc.L_betaf)
        assert row["alpha_deg"] == pytest.approx(5.0, abs=0.3)
        later = (t >= t_up) & (t < t_up + 0.9) & (np.abs(df["L_injected_Nm"].to_numpy()) > 0)
        ratio = df["N_injected_Nm"].to_numpy()[later] / df["L_injected_Nm"].to_numpy()[later]
        assert ratio == pytest.approx(np.full(ratio.shape, want), rel=2e-3)
        assert want > 2.4


@pytest.mark.slow
def test_simulate_command_broadband_prediction_is_the_batch_workers(monkeypatch, capsys):
    """`hsv simulate` and a Monte Carlo run of the same broadband condition hand the same
    prediction (unit variance of g, the run's tau) to predicted_growth: k_mathieu bit for bit
    (issue 18: the command passed the step-averaged sequence's variance, 0.37 at 20 km, and
    underestimated the broadband correction by that factor).  `hsv run` passes unit variance too."""
    from hsv_jsbsim import cli
    from hsv_jsbsim.batch import worker
    from hsv_jsbsim.jsbsim import predictions

    seen = []
    real = predictions.predicted_growth

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        seen.append((kwargs, out))
        return out

    monkeypatch.setattr(predictions, "predicted_growth", spy)
    cond = {"altitude_m": 20000.0, "mach": 10.0, "beta0_deg": 0.2, "duration_s": 1.0, "seed": 3, "scale": 50.0}
    argv = ["simulate", "--assumptions", "paper", "--altitude", "20000", "--mach", "10", "--beta0", "0.2"]
    argv += ["--duration", "1", "--fluctuation", "broadband", "--scale", "50", "--seed", "3"]
    assert cli.main(argv) == 0
    capsys.readouterr()
    ((kw, pred),) = seen
    assert kw["variance"] == 1.0
    spec = {
        "vehicle": "htv2_like",
        "cg_offset_m": 0.0,
        "altitude_m": cond["altitude_m"],
        "mach": cond["mach"],
        "alpha_deg": 0.0,
        "beta0_deg": cond["beta0_deg"],
        "duration_s": cond["duration_s"],
        "dt_s": 0.001,
        "fluctuation": "broadband",
        "prms_scale": cond["scale"],
        "seed": cond["seed"],
        "assumptions": "paper",
    }
    row = worker.evaluate(spec, worker.worker_cache())
    assert pred["k_mathieu"] == row["k_mathieu"]
    assert row["k_mathieu"] > 0.0  # the paper's undamped equation: only the broadband correction
    script = str(RESOURCE_ROOT / "scripts" / "htv2_like_20km_mach10_yaw_kick.xml")
    assert cli.main(["run", script, "--duration", "0.2", "--fluctuation", "broadband", "--seed", "1"]) == 0
    capsys.readouterr()
    assert seen[-1][0]["variance"] == 1.0 and seen[-1][0]["tau_s"] > 0.0


@pytest.mark.slow
def test_kicked_glide_minus_its_baseline_decays_cleanly_after_every_kick():
    """The trajectory measurement's excitation (issue 18): beta(glide_kicks) - beta(glide) is 0
    until the first kick, then after every kick, from 50 km to 20 km, decays more than 5 decades
    within 6.5 s (the next kick comes at 8 s), and the kicks put no surface at a stop that the baseline does not."""
    from hsv_jsbsim.jsbsim import aircraft as jm
    from hsv_jsbsim.jsbsim.simulation import COMMAND_PROPERTIES

    scripts = RESOURCE_ROOT / "scripts"
    k = run_script(scripts / "htv2_like_glide_50km_to_20km_kicks.xml", record_properties=COMMAND_PROPERTIES)
    b = run_script(scripts / "htv2_like_glide_50km_to_20km.xml")
    n = min(len(k), len(b))
    t = k["time_s"].to_numpy()[:n]
    d = np.abs(k["beta_deg"].to_numpy()[:n] - b["beta_deg"].to_numpy()[:n])
    assert np.all(d[t <= jm.KICK_FIRST_S] == 0.0)
    rud = k["rudder_cmd_deg"].to_numpy()[:n]
    starts = t[1:][(rud[1:] != 0.0) & (rud[:-1] == 0.0)]
    np.testing.assert_allclose(starts, jm.glide_kick_times_s()[: len(starts)], atol=0.011)
    assert len(starts) >= 13
    h = k["altitude_m"].to_numpy()[:n]
    for t0 in starts:
        if t0 + 6.5 > t[-1]:
            break
        peak = d[(t >= t0) & (t < t0 + 1.0)].max()
        late = d[(t >= t0 + 6.0) & (t < t0 + 6.5)].max()
        assert 0.05 < peak < 0.5, (t0, peak)  # about 0.1 deg at every altitude (qbar-scaled kick)
        assert np.log10(peak / late) > 5.0, (t0, h[t >= t0][0], peak, late)
    extra_stops = (k["surfaces_at_stop"].to_numpy()[:n] > 0) & (b["surfaces_at_stop"].to_numpy()[:n] == 0)
    assert not extra_stops.any(), t[extra_stops][:5]
    assert h[t >= starts[0]][0] > 49000.0 and h[-1] < 20100.0  # the kicks span 50 km to 20 km


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"assumptions": "exact"}, "assumptions"),
        ({"fluctuation": {"model": "sine", "freq_hz": 100.0}}, "steps per period"),
        ({"mach": 40.0}, "outside the aero database"),
        ({"altitude_m": 95000.0}, "altitude"),
        ({"duration_s": -1.0}, "duration_s"),
        ({"fluctuation": {"model": "sine", "freq_hz": 1.0, "sclae": 2.0}}, "unknown fluctuation key"),
    ],
)
def test_bad_input(vehicle, kwargs, match):
    args = {"altitude_m": ALT, "mach": MACH, "duration_s": 1.0}
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        simulate(vehicle, **args)


def test_aircraft_without_the_hsv_properties_is_refused(tmp_path):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    from jsbsim_minimal import write_minimal_aircraft

    root = write_minimal_aircraft(tmp_path, name="bare")
    with pytest.raises(InputError, match="lacks the properties"):
        simulate(root / "aircraft" / "bare" / "bare.xml", ALT, MACH, duration_s=0.1)
    with pytest.raises(InputError, match="no JSBSim aircraft file"):
        simulate(tmp_path / "aircraft" / "nothing" / "nothing.xml", ALT, MACH)


@pytest.mark.slow
def test_cli_simulate_and_plot(tmp_path):
    out = tmp_path / "run.csv"
    cmd = [
        sys.executable,
        "-m",
        "hsv_jsbsim",
        "simulate",
        "--duration",
        "2",
        "--beta0",
        "0.5",
        "--fluctuation",
        "sine",
        "--freq",
        "1",
        "--scale",
        "1",
        "--assumptions",
        "paper",
        "--out",
        str(out),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "k JSBSim" in res.stdout and "k 1-DOF Mathieu" in res.stdout and "k lateral, forced" in res.stdout
    assert "k lateral, unforced" in res.stdout and "[95 %: " in res.stdout
    assert "mechanism, lateral:" in res.stdout and "mechanism of the run:" in res.stdout
    assert out.is_file() and (tmp_path / "run.csv.json").is_file()
    side = json.loads((tmp_path / "run.csv.json").read_text())
    from hsv_jsbsim.stability.mechanism import MECHANISMS

    assert side["mechanism"] in MECHANISMS and side["k_verdict"] in ("growing", "decaying", "neutral", "undetermined")
    lo, hi = side["k_ci_log10_per_s"]
    assert f"[95 %: {lo:+.4f}, {hi:+.4f}]" in res.stdout
    png = tmp_path / "run.png"
    res = subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", "plot", str(out), "--out", str(png)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    assert png.stat().st_size > 1000
    res = subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", "simulate", "--fluctuation", "sine", "--out", "x.txt"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 2 and "error" in res.stderr and len(res.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_predicted_growth_uses_the_runs_trim(vehicle):
    """predicted_growth builds the lateral model at the run's trim (alpha_trim_deg,
    elevator_trim_deg): its k_lateral is JSBSim's k of that run (full physics, SAS-damped Dutch
    roll, 1 Hz sine at scale 1) within 0.5 %; the untrimmed fallback (the tables' vertical trim) is
    also within 5 %."""
    import warnings

    fl = {"model": "sine", "freq_hz": 1.0, "scale": 1.0}
    df = simulate(vehicle, ALT, MACH, beta0_deg=0.01, duration_s=3.55, dt_s=0.001, fluctuation=fl, hold_mach=True)
    t, beta = df["time_s"].to_numpy(), df["beta_deg"].to_numpy()
    sel = (t >= 0.5 - 1e-9) & (t <= 3.5 + 1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k_run = growth.estimate_growth(t[sel], beta[sel], freq_hz=1.0).k_log10_per_s
    at = df.attrs
    pred = predicted_growth(
        vehicle, ALT, MACH, 0.0, fl, alpha_trim_deg=at["alpha_trim_deg"], elevator_trim_deg=at["elevator_trim_deg"]
    )
    assert k_run < -0.5  # the scheduled LQR's slowest root, about -2 1/s
    assert pred["k_lateral"] == pytest.approx(k_run, rel=0.005)
    assert pred["lateral_alpha_deg"] == at["alpha_trim_deg"]
    assert "run's trim" in pred["lateral_note"]
    approx = predicted_growth(vehicle, ALT, MACH, 0.0, fl)
    assert approx["k_lateral"] == pytest.approx(k_run, rel=0.05)
    assert "vertical trim" in approx["lateral_note"]


# ---------------------------------------------------------------------------------------------
# the one pitch-SAS design and the one gravity, against independent references
# ---------------------------------------------------------------------------------------------


def _old_pitch_sas_gains(m_alpha, m_delta, omega, zeta):
    """The design simulation.py used before issue 12 (Z_alpha and M_q dropped), kept here as the
    counter-example the reference must reject."""
    return {"k_alpha_deg_per_rad": -(omega**2 + m_alpha) / m_delta, "k_q_deg_per_rad_s": -2.0 * zeta * omega / m_delta}


def test_pitch_sas_places_the_short_period_roots():
    """The one pitch-SAS design (stability.sas) with the derivatives JSBSim's trim measures places
    the short-period roots at s^2 + 2 zeta w s + w^2: checked (1) on the 2x2 short-period matrix
    by numpy.linalg.eigvals against numpy.roots of the target polynomial, and (2) on JSBSim itself,
    whose closed-loop (alpha, q) Jacobian with the aircraft's FCS pitch hold engaged is measured by
    central differences of aero/alphadot and qdot.  The design simulation.py had before (Z_alpha
    and M_q dropped) misses the roots in both; with the model's own simplification (no elevator
    lift Z_delta) the new design is within 0.5 % in JSBSim."""
    pytest.importorskip("jsbsim")
    ref = resolve_aircraft("htv2_like", "full")
    fdm = load(ref)
    fdm.set_dt(0.001)
    set_integrators(fdm)
    trim = trim_full(fdm, ALT, MACH, 0.0, True)
    q0 = arc_pitch_rate(fdm)
    za, mq, me = trim["z_alpha_per_s"], trim["dqdot_dq_per_s"], trim["dqdot_delevator_per_s2_deg"]
    ma = math.degrees(trim["dqdot_dalpha_per_s2_deg"])
    target = np.sort_complex(np.roots([1.0, 2.0 * Z * W, W * W]))
    designs = {"new": pitch_sas_gains(za, ma, mq, me), "old": _old_pitch_sas_gains(ma, me, W, Z)}

    def model_roots(g):
        A = np.array([[-za, 1.0], [ma + me * g["k_alpha_deg_per_rad"], mq + me * g["k_q_deg_per_rad_s"]]])
        return np.sort_complex(np.linalg.eigvals(A))

    def jsbsim_roots(g):
        engage_fcs_pitch_hold(fdm, trim, q0, g)
        a0 = trim["alpha_trim_deg"]

        def f(da_deg, dq):
            set_initial_conditions(fdm, ALT, MACH, a0 + da_deg, 0.0, q0 + dq)
            return np.array([fdm["aero/alphadot-rad_sec"], fdm["accelerations/qdot-rad_sec2"]])

        h_deg, h_q = 0.01, 1e-3
        J = np.column_stack(
            [(f(h_deg, 0.0) - f(-h_deg, 0.0)) / (2.0 * math.radians(h_deg)), (f(0.0, h_q) - f(0.0, -h_q)) / (2.0 * h_q)]
        )
        return np.sort_complex(np.linalg.eigvals(J))

    miss = {}
    for name, g in designs.items():
        rm, rj = model_roots(g), jsbsim_roots(g)
        miss[name] = (np.max(np.abs(rm - target)) / W, np.max(np.abs(rj - target)) / W)
        print(
            f"{name}: gains {g}; model roots {rm}, JSBSim roots {rj}, target {target}; "
            f"relative miss model {miss[name][0]:.3g}, JSBSim {miss[name][1]:.3g}"
        )
    assert miss["new"][0] < 1e-9
    assert miss["old"][0] > 1e-2
    assert miss["new"][1] < 5e-3 < 1e-2 < miss["old"][1]


@pytest.mark.slow
def test_gravity_is_jsbsims():
    """hsv_jsbsim.earth.gravity_m_s2 (WGS84 J2) equals JSBSim's own accelerations/gravity-ft_sec2
    on a loaded aircraft at the equator to 1e-8 (and at 30 deg latitude to 1e-6), 0 to 80 km;
    the inverse-square g0 (R/(R+h))^2 the lateral model used before is 8e-4 off."""
    pytest.importorskip("jsbsim")
    fdm = load(resolve_aircraft("htv2_like", "full"))
    for lat, rtol in ((0.0, 1e-8), (30.0, 1e-6)):
        for h in (0.0, 20000.0, 50000.0, 80000.0):
            fdm["ic/lat-geod-deg"] = lat
            fdm["ic/long-gc-deg"] = 0.0
            fdm["ic/h-sl-ft"] = h / FT_M
            fdm["ic/mach"] = 10.0
            assert fdm.run_ic()
            g_jsbsim = fdm["accelerations/gravity-ft_sec2"] * FT_M
            g_inverse_square = G0 * (EARTH_RADIUS_M / (EARTH_RADIUS_M + h)) ** 2
            print(
                f"lat {lat} h {h}: JSBSim {g_jsbsim!r}, earth {earth.gravity_m_s2(h, lat)!r}, "
                f"inverse-square {g_inverse_square!r}"
            )
            assert float(earth.gravity_m_s2(h, lat)) == pytest.approx(g_jsbsim, rel=rtol)
            if lat == 0.0:
                assert abs(g_inverse_square / g_jsbsim - 1.0) > 5e-4


@pytest.mark.slow
def test_the_record_holds_the_surface_positions_and_their_stops():
    """A trimmed full run at 20 km, Mach 10: the elevator channel starts at JSBSim's own trim
    elevator, no surface reaches its stop, saturated_share is 0; a run that stops at its beta
    limit is a departure (diverged) and not bounded."""
    df = simulate("htv2_like", ALT, MACH, duration_s=1.0)
    assert tuple(df.columns) == COLUMNS
    assert df["elevator_pos_deg"].iloc[0] == pytest.approx(df.attrs["elevator_trim_deg"], abs=1e-6)
    assert (df["surfaces_at_stop"] == 0).all() and df.attrs["saturated_share"] == 0.0
    assert df.attrs["beta_bounded"] is False and math.isnan(df.attrs["saturation_amplitude_deg"])
    d = simulate("htv2_like", ALT, MACH, duration_s=1.0, beta0_deg=1.0, beta_limit_deg=0.5)
    assert d.attrs["diverged"] and d.attrs["beta_bounded"] is False


def test_saturated_share_counts_rows_with_any_surface_at_a_stop():
    from hsv_jsbsim.jsbsim.history import history

    n = 40
    out = {c: np.zeros(n) for c in COLUMNS}
    out["time_s"] = np.arange(n) * 0.01
    out["beta_deg"] = np.exp(-out["time_s"]) * np.cos(20 * out["time_s"])
    out["surfaces_at_stop"] = np.r_[np.zeros(30), np.ones(6), 2 * np.ones(4)]
    df = history(out, False, {}, None, None)
    assert df.attrs["saturated_share"] == pytest.approx(10 / 40)
    out["surfaces_at_stop"] = np.full(n, np.nan)
    assert math.isnan(history(out, False, {}, None, None).attrs["saturated_share"])


@pytest.mark.slow
def test_paper_mode_tongue_saturates_into_a_bounded_oscillation():
    """Paper mode, 20 km, Mach 10, sine 1 Hz, scale 35, beta0 0.01 deg: the linear models put
    the condition inside the first tongue (k about 0.19 log10/s, unforced roots on the
    imaginary axis), JSBSim's beta grows a hundredfold and then stops near 1 deg (the tables'
    Cn(beta) nonlinearity detunes the tongue): a bounded parametric resonance."""
    from hsv_jsbsim.jsbsim.predictions import predicted_growth, run_mechanism_attrs
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    fl = {"model": "sine", "freq_hz": 1.0, "scale": 35.0}
    df = simulate("htv2_like", ALT, MACH, assumptions="paper", fluctuation=fl, beta0_deg=0.01, duration_s=60.0)
    pred = predicted_growth(load_vehicle("htv2_like"), ALT, MACH, fluctuation=fl, assumptions="paper")
    assert pred["k_lateral"] > 0.1 and pred["mechanism_linear"] == "parametric_resonance"
    got = run_mechanism_attrs(df.attrs, pred)
    assert not df.attrs["diverged"]
    assert got["mechanism"] == "parametric_resonance" and got["resonance_bounded"] is True
    amp = df.attrs["saturation_amplitude_deg"]
    assert 0.5 < amp < 2.0 and amp == pytest.approx(df["beta_deg"][df["time_s"] > 30.0].abs().max())


@pytest.mark.slow
def test_estimate_growth_on_the_default_record_gives_the_runs_own_k(vehicle):
    """Issue 13: the post-processor owns its window, so a user who feeds the default 20 s, 20 km,
    Mach 10 record to estimate_growth gets the k the run reports (it decays at about -1.43 log10/s
    onto a round-off floor near 2e-8 deg after about 4 s; a whole-record fit gave -0.025), with a
    decaying verdict whose interval holds the 4-state lateral model's k within 5 %."""
    df = simulate(vehicle, 20000.0, 10.0)
    assert df.attrs["fluctuation"] is None  # the default run: no forcing, so no forcing frequency
    est = growth.estimate_growth(df["time_s"].to_numpy(), df["beta_deg"].to_numpy())
    assert est.k_log10_per_s == df.attrs["k_log10_per_s"]
    assert est.verdict == df.attrs["k_verdict"] == "decaying"
    k_lat = float(
        predicted_growth(
            vehicle,
            20000.0,
            10.0,
            alpha_trim_deg=df.attrs["alpha_trim_deg"],
            elevator_trim_deg=df.attrs["elevator_trim_deg"],
        )["k_lateral"]
    )
    assert est.k_log10_per_s == pytest.approx(k_lat, rel=0.05)
