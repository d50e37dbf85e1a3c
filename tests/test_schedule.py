"""The scheduled SAS (issue 14 item 3): hsv_jsbsim.stability.schedule (LQR and pole-placement gains
over Mach x qbar), its use by the lateral model, the mechanism map's saturation test and the JSBSim
spot checks.  Independent references: scipy.linalg.solve_continuous_are (the Riccati equation),
scipy.linalg.expm (the closed-loop response), the US Standard Atmosphere (the qbar inversion) and
JSBSim runs (tests/test_jsbsim_model.py checks the aircraft's FCS tables against scheduled_gains)."""

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are

from hsv_jsbsim.aero.atmosphere import atmosphere
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.stability import lateral
from hsv_jsbsim.stability import schedule as sch
from hsv_jsbsim.vehicle.geometry import default_vehicle, load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def design(vehicle):
    return sch.schedule_for(vehicle)


def test_lqr_gains_solve_the_riccati_equation_like_scipy():
    rng = np.random.default_rng(7)
    A = rng.normal(size=(12, 4, 4)) * 3.0
    B = rng.normal(size=(12, 4, 2))
    Q = np.diag([4.0, 1.0, 0.5, 2.0])
    R = np.diag([0.3, 2.0])
    K, P = sch.lqr_gains(A, B, Q, R)
    for i in range(len(A)):
        P_ref = solve_continuous_are(A[i], B[i], Q, R)
        np.testing.assert_allclose(P[i], P_ref, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(K[i], np.linalg.solve(R, B[i].T @ P_ref), rtol=1e-8, atol=1e-10)
        assert np.all(np.linalg.eigvals(A[i] - B[i] @ K[i]).real < 0)


def test_lqr_gains_nan_where_not_stabilisable():
    A = np.diag([1.0, -1.0])  # the unstable mode has no input
    B = np.array([[0.0], [1.0]])
    K, P = sch.lqr_gains(A, B, np.eye(2), np.eye(1))
    assert np.all(np.isnan(K)) and np.all(np.isnan(P))


def test_bandwidth_limit_is_the_smallest_weight_that_holds_it():
    rng = np.random.default_rng(11)
    A = rng.normal(size=(6, 4, 4))
    B = rng.normal(size=(6, 4, 2)) * 50.0  # a lot of authority: the plain LQR is fast
    Q, R = np.eye(4) * 100.0, np.eye(2)
    wmax = 20.0
    _K, rho, lam = sch.bandwidth_limited_lqr(A, B, Q, R, wmax)
    assert np.all(np.abs(lam).max(axis=-1) <= wmax * (1 + 1e-9))
    assert np.all(lam.real.max(axis=-1) < 0)
    for i in range(len(A)):
        if rho[i] > 1.0:  # a slightly cheaper control would be too fast
            Kl, _ = sch.lqr_gains(A[i], B[i], Q, R * rho[i] * (1 - 1e-6))
            assert np.abs(np.linalg.eigvals(A[i] - B[i] @ Kl)).max() > wmax * (1 - 1e-6)
    with pytest.raises(InputError, match="omega_max"):
        sch.bandwidth_limited_lqr(A, B, Q, R, 0.0)


def test_altitude_for_qbar_inverts_the_atmosphere():
    h = np.array([0.0, 12_000.0, 20_000.0, 47_500.0, 60_000.0, 85_000.0])
    mach = np.array([5.0, 7.0, 10.0, 25.0, 5.0, 12.0])
    atm = atmosphere(h)
    qbar = 0.5 * sch.GAMMA_AIR * np.asarray(atm.pressure_Pa) * mach**2
    got, inside = sch.altitude_for_qbar_m(qbar, mach)
    assert inside.all()
    np.testing.assert_allclose(got, h, atol=0.05)
    _, inside = sch.altitude_for_qbar_m(1e8, 5.0)  # more than sea-level pressure
    assert not inside
    with pytest.raises(InputError):
        sch.altitude_for_qbar_m(-1.0, 5.0)


def test_design_stabilises_every_breakpoint_within_the_bandwidth(design):
    inside = design["in_atmosphere"].values
    assert inside.sum() >= 0.95 * inside.size
    re = design["max_real_closed_per_s"].values[inside]
    ab = design["max_abs_closed_per_s"].values[inside]
    assert np.all(re < -1.0)  # every closed-loop root decays faster than e^-t
    assert np.all(ab <= design.attrs["lqr_omega_max_rad_s"] * (1 + 1e-6))
    # where the bare airframe diverges (static or dynamic) the law still holds it
    assert np.any(design["max_real_open_per_s"].values[inside] > 0.5)
    assert np.all(np.isfinite(design["gain_lateral_normalised"].values)) and design["stabilisable"].values.all()


def test_scheduled_gains_are_the_designs_at_breakpoints_and_interpolate_between(design):
    ms, lq = design["mach"].values, design["log10_qbar"].values
    i, j = 3, 8
    g = sch.scheduled_gains(design, ms[i], 10 ** lq[j])
    np.testing.assert_allclose(g["lateral"], design["gain_lateral"].values[i, j], rtol=1e-12, atol=1e-12)
    # halfway in Mach and in log10 qbar: the mean of the four corners' normalised gains
    m_mid, q_mid = 0.5 * (ms[i] + ms[i + 1]), 10 ** (0.5 * (lq[j] + lq[j + 1]))
    G = design["gain_lateral_normalised"].values
    want = 0.25 * (G[i, j] + G[i + 1, j] + G[i, j + 1] + G[i + 1, j + 1]) * sch.QBAR_REF_PA / q_mid
    np.testing.assert_allclose(sch.scheduled_gains(design, m_mid, q_mid)["lateral"], want, rtol=1e-12)
    # ends held (as JSBSim's tables do)
    lo = sch.scheduled_gains(design, 1.0, 10 ** lq[0] / 10)["lateral"]
    np.testing.assert_allclose(lo, design["gain_lateral"].values[0, 0], rtol=1e-12)


def test_lateral_model_closes_the_loop_with_the_scheduled_gains(vehicle, design):
    """A0 with the law = A0 of the bare airframe - B K, K the schedule at that (Mach, qbar)."""
    m, h, a, e = 12.0, 37_000.0, 3.0, -1.0
    bare_sas = {"lqr_schedule_enabled": 0.0}
    bare = lateral.linear_model(vehicle, m, h, a, elevator_deg=e, sas=bare_sas)
    closed = lateral.linear_model(vehicle, m, h, a, elevator_deg=e)
    B = np.stack([bare.derivatives["B_aileron"], bare.B_rudder], axis=-1)
    K = sch.scheduled_gains(design, m, float(bare.derivatives["qbar_Pa"]))["lateral"]
    np.testing.assert_allclose(closed.A0, bare.A0 - B @ K, rtol=1e-12, atol=1e-9)


def test_surface_demand_is_the_peak_of_the_closed_loop_response(vehicle):
    m, h, a, e = 6.0, 35_000.0, 12.0, 1.5
    mod = lateral.linear_model(vehicle, m, h, a, elevator_deg=e)
    got = lateral.surface_demand(vehicle, mod, e, beta0_deg=1.0)
    # independent: the matrix exponential on a dense grid
    t = np.linspace(0.0, lateral.SATURATION_HORIZON_S, 20001)
    x0 = np.array([math.radians(1.0), 0.0, 0.0, 0.0])
    step = expm(mod.A0 * (t[1] - t[0]))
    X = np.empty((t.size, 4))
    X[0] = x0
    for k in range(1, t.size):
        X[k] = step @ X[k - 1]
    ch = {
        "aileron": np.degrees(X @ mod.derivatives["K_aileron"]),
        "rudder": np.degrees(X @ mod.derivatives["K_rudder"]),
    }
    for n, s in enumerate(vehicle.control_surfaces):
        d = sum(g * (e if c == "elevator" else ch[c]) for c, g in s.channels.items())
        lo, hi = s.deflection_limits_deg
        want = np.max(np.maximum(np.where(d > 0, d / hi, 0), np.where(d < 0, d / lo, 0)))
        assert got[n] == pytest.approx(want, rel=2e-3), s.name


def test_mechanism_map_with_the_schedule_is_stable_where_the_low_fins_were_not(vehicle):
    """The default vehicle with its scheduled SAS is stable at every trimmed cell of the study
    envelope (Mach 5-25, 20-60 km); the 0.1 vehicle with its hand-tuned loops is not (static
    divergence at Mach 20-25 low down, the surfaces at their stops high up)."""
    machs, alts = [5.0, 8.0, 12.0, 20.0, 25.0], [20_000.0, 35_000.0, 50_000.0]
    new = lateral.mechanism_map(vehicle, machs, alts)
    old = lateral.mechanism_map(load_vehicle("htv2_like_low_fins"), machs, alts)
    tr = new["trimmed"].values
    assert set(new["mechanism"].values[tr]) == {"stable"}
    assert np.all(new["surface_demand"].values[tr] < 1.0)
    assert "static_divergence" in set(old["mechanism"].values.ravel())
    assert "control_saturation" in set(old["mechanism"].values.ravel())
    assert new.attrs["lqr_schedule"] == 1 and old.attrs["lqr_schedule"] == 0


@pytest.mark.slow
def test_jsbsim_spot_checks_agree_with_the_map():
    """JSBSim runs (no fluctuation, 1 deg initial sideslip, the aircraft's own SAS) do what the
    linear model predicts at their trim: the default is stable at a spread of cells, the 0.2
    vehicle diverges statically at Mach 20-25, 20 km, and saturates at Mach 5, 25 km."""
    from hsv_jsbsim.jsbsim.spotcheck import spot_check_map

    for name, machs, alts, expect in (
        ("htv2_like", [5.0, 15.0, 25.0], [20_000.0, 60_000.0], {"stable"}),
        (
            "htv2_like_low_fins",
            [5.0, 20.0],
            [20_000.0, 25_000.0],
            {"stable", "static_divergence", "control_saturation"},
        ),
    ):
        v = load_vehicle(name)
        ds = lateral.mechanism_map(v, machs, alts)
        df = spot_check_map(v, ds, per_region=1, duration_s=6.0)
        assert set(df["observed"]) == expect, df.to_string()
        assert df["agree"].all(), df.to_string()
