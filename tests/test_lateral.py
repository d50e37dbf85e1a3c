"""Tests of the 4-state linear periodic lateral model (hsv_jsbsim.stability.lateral).

Independent references: the paper's Mathieu equation (mathieu.growth_rate, Hill's determinant)
for assumptions="paper"; the rigid-body Euler equations with the full 3 x 3 inertia tensor for
the roll/yaw coupling; a tight-tolerance scipy solve_ivp monodromy for the Floquet k; an exactly
constructed damped oscillator for damped_mathieu; JSBSim (simulation.simulate) for the full model.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim import linearization
from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.vehicle.geometry import default_vehicle, load_vehicle

IB, IP, IR, IPHI = range(4)
#: the rudder-channel loops other than the yaw damper switched off (sas override)
NO_RUDDER_SAS = {
    "sideslip_feedback_enabled": 0.0,
    "aileron_rudder_interconnect_enabled": 0.0,
    "lqr_schedule_enabled": 0.0,
}


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def low_fins():
    """The 0.1 vehicle (preset htv2_like_low_fins, hand-tuned lateral loops): the yaw-damper and
    static-divergence physics below need its roll hold alone (LCDP < 0) and its Mach-20 divergence,
    which the default's scheduled LQR removes."""
    return load_vehicle("htv2_like_low_fins")


@pytest.fixture(scope="module")
def paper20(vehicle):
    return lateral.linear_model(vehicle, 10.0, 20000.0, 0.0, assumptions="paper")


@pytest.fixture(scope="module")
def full20(vehicle):
    return lateral.linear_model(vehicle, 10.0, 20000.0, 0.0, assumptions="full")


def _tongue_scale(a, b, f):
    """A scale s that puts (a, s b) inside an instability tongue of the undamped Mathieu
    equation (k clearly > 0), from a sweep of mathieu.growth_rate (the paper's model)."""
    s = np.geomspace(1.0, 3000.0, 600)
    k = mathieu.growth_rate(a, s * b, f)
    i = int(np.argmax(k > 0.05))
    assert k[i] > 0.05
    return float(s[i])


# ----------------------------------------------------------------------------- paper reduction
def test_paper_beta_equation_is_mathieu(paper20):
    """beta' = c.x with c = A0[beta] and A1[beta] = 0, so beta'' = c A0 x + s sin(wt) c A1 x:
    both must be pure -a beta and -b beta with the a, b of fluctuation.mathieu_coefficients."""
    a, b = float(paper20.coefficients.a), float(paper20.coefficients.b)
    A0, A1 = paper20.A0, paper20.A1
    assert np.all(A1[IB] == 0.0)
    np.testing.assert_allclose((A0 @ A0)[IB], [-a, 0.0, 0.0, 0.0], rtol=1e-14, atol=1e-12 * a)
    np.testing.assert_allclose((A0 @ A1)[IB], [-b, 0.0, 0.0, 0.0], rtol=1e-14, atol=1e-12 * abs(b))
    assert a > 0  # weathercock-stable at Mach 10, alpha 0 (Cn_beta > 0, JSBSim signs)


def test_paper_beta_equation_with_alpha(vehicle):
    m = lateral.linear_model(vehicle, 10.0, 30000.0, 3.0, assumptions="paper")
    a, b = float(m.coefficients.a), float(m.coefficients.b)
    np.testing.assert_allclose((m.A0 @ m.A0)[IB], [-a, 0, 0, 0], rtol=1e-13, atol=1e-12 * abs(a))
    np.testing.assert_allclose((m.A0 @ m.A1)[IB], [-b, 0, 0, 0], rtol=1e-13, atol=1e-12 * abs(b))


@pytest.mark.parametrize("freq_hz", [1.0, 10.0])
def test_paper_growth_rate_equals_mathieu(paper20, freq_hz):
    a, b = float(paper20.coefficients.a), float(paper20.coefficients.b)
    s_t = _tongue_scale(a, b, freq_hz)
    scales = np.array([0.0, 0.5 * s_t, s_t, 1.3 * s_t])
    k_lat = paper20.growth_rate(freq_hz, scales)
    k_ref = mathieu.growth_rate(a, scales * b, freq_hz)  # Hill's determinant, independent
    assert k_ref[2] > 0.05
    np.testing.assert_allclose(k_lat, k_ref, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(paper20.paper_growth_rate(freq_hz, scales), k_ref, rtol=1e-12, atol=0)


def test_paper_damped_mathieu_is_the_paper(paper20):
    dm = paper20.damped_mathieu()
    np.testing.assert_allclose(dm.a, paper20.coefficients.a, rtol=1e-12)
    np.testing.assert_allclose(dm.b, paper20.coefficients.b, rtol=1e-9)
    assert abs(dm.damping) < 1e-9


# ----------------------------------------------------------------------------- full model
@pytest.mark.slow
def test_inertia_coupling_matches_euler_equations(vehicle):
    """Rows p', r' of A0 (no SAS) equal J^-1 M with J the 3 x 3 inertia tensor of the vehicle
    (standard tensor, off-diagonal -Ixz: Euler's equations J w' = M linearised)."""
    m = lateral.linear_model(vehicle, 10.0, 30000.0, 2.0, roll_hold=False, yaw_damper=False, sas=NO_RUDDER_SAS)
    J = np.asarray(vehicle.mass_properties().inertia)
    assert J[0, 2] != 0.0
    d = m.derivatives
    for col, key in ((IB, "beta"), (IP, "p"), (IR, "r")):
        M = np.array([float(d["L"][key]), 0.0, float(d["N"][key])])
        w_dot = np.linalg.solve(J, M)
        np.testing.assert_allclose(m.A0[[IP, IR], col], w_dot[[0, 2]], rtol=1e-12)


def test_full_signs_and_kinematics(full20, vehicle):
    """JSBSim conventions: with Cn_beta > 0 a positive beta yaws the nose right (r' > 0), which
    reduces beta (beta' = -r); side force opposes sideslip (Y_beta < 0); Cl_p < 0 damps roll."""
    d = full20.derivatives
    assert float(full20.coefficients.Cn_beta) > 0
    assert float(d["N"]["beta"]) > 0
    # beta' r-entry: -cos(alpha0) + Y_r/(mV) + the side force of the rudder loop's r feedback
    d_r = d["K_rudder"][IR] * full20.B_rudder[IB] + d["K_aileron"][IR] * d["B_aileron"][IB]
    assert full20.A0[IB, IR] == pytest.approx(
        -1.0 + float(d["Y"]["r"]) / (d["mass_kg"] * float(d["V_m_s"])) + d_r, rel=1e-12
    )
    assert full20.A0[IB, IB] < 0 and float(d["aero"]["CY_beta"]) < 0
    assert float(d["aero"]["Cl_p"]) < 0 and float(d["aero"]["Cn_r"]) < 0
    # roll hold: phi > 0 (right wing down) commands aileron < 0, which rolls left (p' < 0)
    assert full20.A0[IP, IPHI] < 0
    # the fluctuation enters the moment equations only, in beta
    nz = np.argwhere(full20.A1 != 0)
    assert {tuple(x) for x in nz} <= {(IP, IB), (IR, IB)}


def _monodromy_ivp(A0, A1, f):
    w = 2 * np.pi * f

    def rhs(t, y):
        return ((A0 + A1 * np.sin(w * t)) @ y.reshape(4, 4)).ravel()

    sol = solve_ivp(rhs, (0.0, 1.0 / f), np.eye(4).ravel(), method="DOP853", rtol=1e-12, atol=1e-12)
    M = sol.y[:, -1].reshape(4, 4)
    return np.log10(np.max(np.abs(np.linalg.eigvals(M)))) * f


@pytest.mark.parametrize(
    "freq_hz,alt_m,scale,roll_hold",
    [(1.0, 20000.0, 40.0, True), (1.0, 40000.0, 10.0, False), (10.0, 30000.0, 60.0, True)],
)
def test_full_growth_rate_against_solve_ivp(vehicle, freq_hz, alt_m, scale, roll_hold):
    m = lateral.linear_model(vehicle, 10.0, alt_m, 1.0, roll_hold=roll_hold)
    k_ref = _monodromy_ivp(m.A0, scale * m.A1, freq_hz)
    assert float(m.growth_rate(freq_hz, scale)) == pytest.approx(k_ref, rel=1e-7, abs=1e-8)


def test_default_steps_converged(vehicle):
    from hsv_jsbsim.stability._core import floquet

    m = lateral.linear_model(vehicle, 10.0, np.array([20000.0, 35000.0, 50000.0]), 0.0)
    A0, A1 = m._stack(np.array([[0.0], [5.0], [20.0]]))
    for f in (1.0, 10.0):
        fine = 4 * floquet.linear_steps(A0, A1, 2 * np.pi * f)
        k_ref = mathieu.floquet_growth_rate(A0, A1, f, steps_per_period=fine)
        np.testing.assert_allclose(m.growth_rate(f, np.array([[0.0], [5.0], [20.0]])), k_ref, rtol=0, atol=1e-8)


def test_vectorised_equals_pointwise(vehicle):
    alts = np.array([20000.0, 45000.0])
    machs = np.array([[6.0], [12.0]])
    m = lateral.linear_model(vehicle, machs, alts, 0.0)
    assert m.A0.shape == (2, 2, 4, 4)
    k = m.growth_rate(10.0, 3.0)
    for i in range(2):
        for j in range(2):
            mj = lateral.linear_model(vehicle, float(machs[i, 0]), float(alts[j]), 0.0)
            np.testing.assert_allclose(mj.A0, m.A0[i, j], rtol=1e-12, atol=1e-12)
            assert float(mj.growth_rate(10.0, 3.0)) == pytest.approx(float(k[i, j]), abs=1e-9)


def test_damped_mathieu_exact_for_embedded_oscillator(full20):
    """A 4-state system built as a damped Mathieu oscillator in (beta, beta') plus two decoupled
    stable modes, seen through a random change of the other coordinates: the projection must
    return its a, b, c exactly."""
    a, b, c = 42.0, 7.0, 0.6
    Az = np.zeros((4, 4))
    Az[0, 1] = 1.0
    Az[1, 0], Az[1, 1] = -a, -c
    Az[2, 2], Az[3, 3] = -30.0, -3.0
    A1z = np.zeros((4, 4))
    A1z[1, 0] = -b
    rng = np.random.default_rng(3)
    T = np.eye(4)
    T[1:, :] = rng.normal(size=(3, 4)) + 2 * np.eye(4)[1:]  # beta = z0 kept as the first state
    Ti = np.linalg.inv(T)
    # x = T z: beta = x0 = z0 + ... keep the beta row of T equal to e0
    A0 = T @ Az @ Ti
    A1 = T @ A1z @ Ti
    from dataclasses import replace

    model = replace(full20, A0=A0, A1=A1)
    dm = model.damped_mathieu()
    assert dm.a == pytest.approx(a, rel=1e-10)
    assert dm.damping == pytest.approx(c, rel=1e-9)
    assert dm.b == pytest.approx(b, rel=1e-9)
    assert float(dm.growth_rate(1.0, 1.0)) == pytest.approx(float(model.growth_rate(1.0, 1.0)), abs=1e-7)


# ----------------------------------------------------------------------------- yaw damper
def test_with_yaw_damper_equals_builder(vehicle, full20):
    direct = lateral.linear_model(vehicle, 10.0, 20000.0, 0.0, yaw_damper_gain_deg_per_deg_s=2.5)
    np.testing.assert_allclose(full20.with_yaw_damper(2.5).A0, direct.A0, rtol=1e-12, atol=1e-9)
    kr0 = full20.sas["yaw_damper_kr_deg_per_deg_s"]  # the vehicle's own damper gain
    sweep = full20.with_yaw_damper(np.array([kr0, 2.5]))
    np.testing.assert_allclose(sweep.A0[0], full20.A0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sweep.A0[1], direct.A0, rtol=1e-12, atol=1e-9)


def test_required_yaw_damper_gain_is_the_smallest(low_fins):
    vehicle = low_fins
    # the roll hold alone (LCDP < 0: divergent without a strong yaw damper)
    full20 = lateral.linear_model(vehicle, 10.0, 20000.0, 0.0, sas=NO_RUDDER_SAS)
    res = lateral.required_yaw_damper_gain(full20, 1.0, 1.0, gain_max=10.0, rtol=1e-3)
    assert res.k_without > 0
    assert np.isfinite(res.gain) and res.gain > 0
    k_at = float(full20.with_yaw_damper(res.gain).growth_rate(1.0, 1.0))
    k_below = float(full20.with_yaw_damper(res.gain * (1 - 5e-3)).growth_rate(1.0, 1.0))
    assert k_at <= 0.0 < k_below
    # below the gain the sweep never reached the target
    assert np.all(res.k_sweep[res.gains < res.gain * (1 - 5e-3)] > 0)


# ----------------------------------------------------------------------------- maps
def test_stability_maps_small(vehicle):
    ds = lateral.stability_maps(
        vehicle, [1.0, 10.0], altitudes_m=[20000.0, 40000.0], scales=[0.0, 8.0], machs=[8.0, 12.0]
    )
    m = lateral.linear_model(vehicle, 12.0, 40000.0, 0.0)
    assert float(ds["k_full_ma"].sel(freq=10.0, mach=12.0, altitude=40000.0)) == pytest.approx(
        float(m.growth_rate(10.0, 1.0)), abs=1e-9
    )
    a, b = float(m.coefficients.a), float(m.coefficients.b)
    assert float(ds["k_paper_ma"].sel(freq=10.0, mach=12.0, altitude=40000.0)) == pytest.approx(
        float(mathieu.growth_rate(a, b, 10.0)), abs=1e-12
    )
    dis = (ds["k_full_as"] > lateral.K_NEUTRAL) != (ds["k_paper_as"] > lateral.K_NEUTRAL)
    assert bool((dis == ds["disagree_as"]).all())
    tab = lateral.maps_table(ds)
    assert len(tab) == 2 * 2 * 2 + 2 * 2 * 2


# ----------------------------------------------------------------------------- bad input
def test_bad_input(vehicle, full20):
    with pytest.raises(InputError, match="assumptions"):
        lateral.linear_model(vehicle, 10.0, 20000.0, assumptions="simplified")
    with pytest.raises(InputError, match="mach"):
        lateral.linear_model(vehicle, 3.0, 20000.0)
    with pytest.raises(InputError, match="alpha_deg"):
        lateral.linear_model(vehicle, 10.0, 20000.0, alpha_deg=30.0)
    with pytest.raises(InputError, match="altitude"):
        lateral.linear_model(vehicle, 10.0, 95000.0)
    for f in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="freq_hz"):
            full20.growth_rate(f, 1.0)
    with pytest.raises(InputError, match="paper"):
        lateral.linear_model(vehicle, 10.0, 20000.0, assumptions="paper", roll_hold=True)


# ----------------------------------------------------------------------------- JSBSim validation
# The chain check: default vehicle, alpha 0, 20 km, Mach 10, parametric sine at 1 and
# 10 Hz, three scales of the paper's equation (a, scale b) at alpha 0: zero, the centre of the
# first instability tongue (largest k there) and half the tongue's entry scale (stable for the
# paper).  "paper": JSBSim with the paper's assumptions against mathieu.growth_rate(a, s b, f);
# "full": JSBSim with the whole 6-DOF model and the vehicle's lateral SAS (roll hold,
# aileron-rudder interconnect, sideslip feedback, yaw damper; JSBSim trims alpha to ~1 deg)
# against linear_model(...).growth_rate(f, s) at the run's trim.  Growing runs start at a tiny
# sideslip so that |beta| stays in the tables' first segment (0.25 deg) over the fit window.
ALT_M, MACH = 20000.0, 10.0
#: growing runs: fit from GROW_T0_S (fast modes decayed) over whole periods, at most GROW_SPAN_S
#: long and GROW_DECADES of growth (the start sideslip stays well above rounding, ~1e-13 deg)
GROW_T0_S, GROW_SPAN_S, GROW_DECADES = 0.4, 2.0, 4.0
#: decaying runs (full): start sideslip [deg], fit window [s] (the fast SAS modes, -23 1/s and
#: faster, have decayed by 1e-5 at its start)
DECAY_BETA0_DEG, DECAY_WINDOW_S = 0.01, (0.5, 3.5)


def _validation_scales(a, b, f):
    """(stable nonzero, tongue) scales of the paper's equation: half the first scale with
    k > 0.05, and the scale of the largest k between that entry and 1.5 times it."""
    s_entry = _tongue_scale(a, b, f)
    ss = np.linspace(s_entry, 1.5 * s_entry, 200)
    s_t = float(ss[int(np.argmax(mathieu.growth_rate(a, ss * b, f)))])
    return 0.5 * s_entry, s_t


def _jsbsim_k(vehicle, f, s, k_pred, A1_max, assumptions, max_beta_deg=0.25):
    """One JSBSim run and its k (log10/s) over the window the expected k calls for."""
    import warnings

    from hsv_jsbsim.jsbsim import simulation
    from hsv_jsbsim.stability import growth

    # the forcing stiffens the system (p' gets s*A1 ~ 1e5 1/s^2 at 10 Hz, full): JSBSim's
    # step-held moment and Adams-Bashforth 2 need h sqrt(s max|A1|) small
    dt = 1e-3 if 1e-3 * np.sqrt(s * A1_max) <= 0.1 else 5e-5
    T = 1.0 / f
    if k_pred > 0.3:  # fast growth: whole periods from GROW_T0_S, ending near max_beta_deg / 3
        n = max(3, min(int(GROW_SPAN_S / T), int(GROW_DECADES / (k_pred * T))))
        window = (GROW_T0_S, GROW_T0_S + n * T)
        beta0 = (max_beta_deg / 3.0) * 10.0 ** (-k_pred * window[1])
        dur = window[1] + 0.05
    elif assumptions == "full":  # decaying (SAS-damped): a small start, fit after the fast modes
        beta0, window = DECAY_BETA0_DEG, DECAY_WINDOW_S
        dur = window[1] + 0.05
    else:  # paper, slow or no growth: 10 periods of 1 Hz (20 of 10 Hz)
        dur = 10.0 if f == 1.0 else 2.0
        beta0 = (max_beta_deg / 3.0) * 10.0 ** (-max(k_pred, 0.0) * dur)
        window = (0.0, dur)
    df = simulation.simulate(
        vehicle,
        ALT_M,
        MACH,
        beta0_deg=beta0,
        duration_s=dur,
        dt_s=dt,
        fluctuation={"model": "sine", "freq_hz": f, "scale": s},
        beta_limit_deg=6.0,
        hold_mach=assumptions == "full",
        assumptions=assumptions,
    )
    t, beta = df["time_s"].to_numpy(), df["beta_deg"].to_numpy()
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    assert not df.attrs["diverged"] and np.max(np.abs(beta[sel])) < max_beta_deg, ((f, s), beta0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = growth.estimate_growth(t[sel], beta[sel], freq_hz=f)
    return est.k_log10_per_s, est.method, dt, df.attrs


@pytest.fixture(scope="module")
def jsbsim_chain(vehicle):
    """Runs the JSBSim cases once (2 x 6 runs, <= 10 s simulated each) and the linear models."""
    pytest.importorskip("jsbsim")
    mc_paper = lateral.linear_model(vehicle, MACH, ALT_M, 0.0, assumptions="paper").coefficients
    a, b = float(mc_paper.a), float(mc_paper.b)
    out = {"paper": {}, "full": {}, "_a_b": (a, b)}
    trim_model = {}
    for f in (1.0, 10.0):
        s_s, s_t = _validation_scales(a, b, f)
        assert float(mathieu.growth_rate(a, s_s * b, f)) == 0.0 < 0.05 < float(mathieu.growth_rate(a, s_t * b, f))
        for s in (0.0, s_s, s_t):
            k_ref = float(mathieu.growth_rate(a, s * b, f))
            k_j, meth, dt, _ = _jsbsim_k(vehicle, f, s, k_ref, abs(b), "paper")
            out["paper"][(f, s)] = {"k_jsbsim": k_j, "k_ref": k_ref, "method": meth, "dt_s": dt}
            if "model" not in trim_model:  # the run's trim, from a 1 ms run
                from hsv_jsbsim.jsbsim import simulation

                at = simulation.simulate(
                    vehicle, ALT_M, MACH, beta0_deg=0.0, duration_s=0.001, dt_s=0.001, hold_mach=True
                ).attrs
                trim_model["model"] = lateral.linear_model(
                    vehicle, MACH, ALT_M, at["alpha_trim_deg"], elevator_deg=at["elevator_trim_deg"]
                )
            lin = trim_model["model"]
            k_lin = float(lin.growth_rate(f, s))
            k_j, meth, dt, attrs = _jsbsim_k(vehicle, f, s, k_lin, float(np.max(np.abs(lin.A1))), "full")
            out["full"][(f, s)] = {
                "k_jsbsim": k_j,
                "k_ref": k_lin,
                "method": meth,
                "dt_s": dt,
                "k_paper": k_ref,
                "alpha_trim_deg": attrs["alpha_trim_deg"],
            }
    out["_model"] = trim_model["model"]
    return out


def _close(k, ref, rel, abs_):
    return abs(k - ref) <= max(rel * abs(ref), abs_)


def _case(chain, mode, freq_hz, which):
    keys = sorted(k for k in chain[mode] if k[0] == freq_hz)
    return keys[which], chain[mode][keys[which]]


@pytest.mark.slow
@pytest.mark.parametrize("freq_hz", [1.0, 10.0])
@pytest.mark.parametrize("which", [0, 1, 2], ids=["scale0", "stable", "tongue"])
def test_jsbsim_paper_equals_mathieu(jsbsim_chain, freq_hz, which):
    """assumptions="paper": JSBSim's k = mathieu.growth_rate(a, scale b, f) with the a, b of
    fluctuation.mathieu_coefficients, within 1 % (or 0.001 log10/s where k is near 0)."""
    (f, s), r = _case(jsbsim_chain, "paper", freq_hz, which)
    assert _close(r["k_jsbsim"], r["k_ref"], 0.01, 0.001), ((f, s), r)
    if which == 2:
        assert r["k_ref"] > 0.5  # the tongue's centre: clearly unstable


@pytest.mark.slow
@pytest.mark.parametrize("freq_hz", [1.0, 10.0])
@pytest.mark.parametrize("which", [0, 1, 2], ids=["scale0", "stable", "tongue"])
def test_jsbsim_full_equals_lateral_model(jsbsim_chain, freq_hz, which):
    """assumptions="full": JSBSim's k = linear_model(...).growth_rate(f, scale) at the run's trim
    within 5 % (or 0.003 log10/s), over a window where |beta| < 0.25 deg (< 6 deg)."""
    (f, s), r = _case(jsbsim_chain, "full", freq_hz, which)
    assert _close(r["k_jsbsim"], r["k_ref"], 0.05, 0.003), ((f, s), r)
    if which == 0:
        assert r["k_ref"] < -0.5  # the SAS makes the unforced vehicle stable with margin


@pytest.mark.slow
def test_jsbsim_a0_matches_lateral_model(vehicle, jsbsim_chain):
    """The aircraft's own A0 (JSBSim finite differences at the trim, every SAS loop on) and the
    lateral model's A0 from the tables' slopes agree entry by entry within 0.1 % (entries above
    1e-3; the gravity entry, g/V plus the SAS's side force, within 2e-4 1/s: the model neglects
    the curved path)."""
    lin = jsbsim_chain["_model"]
    lin_j = linearization.jsbsim_linearization(vehicle, MACH, ALT_M)
    big = np.abs(lin.A0) > 1e-3
    big[IB, IPHI] = False
    np.testing.assert_allclose(lin_j.A0[big], lin.A0[big], rtol=1e-3)
    # the curved level path the model neglects: (g - V^2/r) vs g, about 1.6e-4 1/s at Mach 10, 30 km
    assert lin_j.A0[IB, IPHI] == pytest.approx(lin.A0[IB, IPHI], abs=2e-4)
    np.testing.assert_allclose(lin_j.A0[~big], lin.A0[~big], atol=2e-4)


def test_flight_path_angle_enters_kinematics_only(vehicle, full20):
    """flight_path_deg = gamma_0 sets theta_0 = alpha_0 + gamma_0 in phi' = p + r tan theta_0 and
    in the gravity entry g cos theta_0 / V, and nothing else; 0 is the default bit for bit."""
    base = lateral.linear_model(vehicle, 10.9, 33000.0, 5.0, elevator_deg=1.8)
    np.testing.assert_array_equal(
        lateral.linear_model(vehicle, 10.9, 33000.0, 5.0, elevator_deg=1.8, flight_path_deg=0.0).A0, base.A0
    )
    glide = lateral.linear_model(vehicle, 10.9, 33000.0, 5.0, elevator_deg=1.8, flight_path_deg=-6.7)
    theta0 = np.radians(5.0 - 6.7)
    assert glide.A0[IPHI, IR] == pytest.approx(np.tan(theta0), rel=1e-14)
    g_over_v = base.derivatives["g_m_s2"] / base.derivatives["V_m_s"]
    assert glide.A0[IB, IPHI] - base.A0[IB, IPHI] == pytest.approx(
        g_over_v * (np.cos(theta0) - np.cos(np.radians(5.0))), rel=1e-9
    )
    same = np.ones((4, 4), dtype=bool)
    same[IPHI, IR] = same[IB, IPHI] = False
    np.testing.assert_array_equal(glide.A0[same], base.A0[same])
    np.testing.assert_array_equal(glide.A1, base.A1)
    # vectorised over instants
    both = lateral.linear_model(vehicle, [10.9, 10.9], 33000.0, 5.0, elevator_deg=1.8, flight_path_deg=[0.0, -6.7])
    np.testing.assert_array_equal(both.A0[1], glide.A0)
    np.testing.assert_array_equal(both.A0[0], base.A0)
    with pytest.raises(InputError, match="flight_path_deg"):
        lateral.linear_model(vehicle, 10.0, 20000.0, flight_path_deg=95.0)
    with pytest.raises(InputError, match="flight_path_deg"):
        lateral.linear_model(vehicle, 10.0, 20000.0, flight_path_deg=[0.0, -6.7])
    with pytest.raises(InputError, match="flight_path_deg"):
        lateral.linear_model(vehicle, 10.0, 20000.0, flight_path_deg=float("nan"))
    with pytest.raises(InputError, match="flight_path_deg"):
        lateral.linear_model(vehicle, 10.0, 20000.0, assumptions="paper", flight_path_deg=-5.0)


def _jsbsim_glide_a0(vehicle, mach, altitude_m, alpha_deg, gamma_deg, elevator_deg):
    """The aircraft's own lateral A0 at a descending wings-level state (JSBSim's initial
    condition with ``ic/gamma-deg``, not a trim), by central differences of the state
    derivatives, each over the state change JSBSim actually set (with gamma != 0 JSBSim's
    initial condition turns a requested sideslip step into a slightly smaller one)."""
    from hsv_jsbsim.jsbsim.aircraft import CHANNEL_CMD_PROPS
    from hsv_jsbsim.jsbsim.fdm import load, reset_initial_condition
    from hsv_jsbsim.jsbsim.simulation import resolve_aircraft
    from hsv_jsbsim.units import FT_M

    fdm = load(resolve_aircraft(vehicle, "full", None))
    fdm.set_dt(0.001)
    fdm[CHANNEL_CMD_PROPS["elevator"]] = float(elevator_deg)

    def at(beta_deg=0.0, p=0.0, r=0.0, phi_deg=0.0):
        reset_initial_condition(fdm)
        for k, val in (
            ("lat-geod-deg", 0.0),
            ("long-gc-deg", 0.0),
            ("h-sl-ft", altitude_m / FT_M),
            ("mach", mach),
            ("alpha-deg", alpha_deg),
            ("beta-deg", beta_deg),
            ("psi-true-deg", 0.0),
            ("gamma-deg", gamma_deg),
            ("phi-deg", phi_deg),
            ("p-rad_sec", p),
            ("q-rad_sec", 0.0),
            ("r-rad_sec", r),
        ):
            fdm[f"ic/{k}"] = val
        assert fdm.run_ic()
        x = [fdm[k] for k in ("aero/beta-rad", "velocities/p-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad")]
        dx = [
            fdm[k]
            for k in (
                "aero/betadot-rad_sec",
                "accelerations/pdot-rad_sec2",
                "accelerations/rdot-rad_sec2",
                "velocities/phidot-rad_sec",
            )
        ]
        return np.array(x), np.array(dx)

    A0 = np.empty((4, 4))
    for j, (key, h) in enumerate(zip(("beta_deg", "p", "r", "phi_deg"), linearization.JSBSIM_FD_STEPS, strict=True)):
        (xp, fp), (xm, fm) = at(**{key: h}), at(**{key: -h})
        A0[:, j] = (fp - fm) / (xp[j] - xm[j])
    return A0


@pytest.mark.slow
def test_jsbsim_glide_a0_needs_flight_path_angle(vehicle):
    """On the glide (33 km, Mach 10.9, alpha 5 deg, gamma -6.7 deg: the 50 -> 20 km script at
    73 s) JSBSim's own A0 has phi'/r = tan(alpha + gamma), which linear_model gives with
    flight_path_deg (and not without: tan 5 deg against tan -1.7 deg); the roll and yaw rows
    (aerodynamics, LQR schedule, inertia) agree within 1e-4, and the least-stable root within
    2e-4 relative with gamma, while without it the root is 1 % off."""
    pytest.importorskip("jsbsim")
    cond = dict(mach=10.9, altitude_m=33000.0, alpha_deg=5.0)
    A_j = _jsbsim_glide_a0(vehicle, **cond, gamma_deg=-6.7, elevator_deg=1.8)
    level = lateral.linear_model(vehicle, **cond, elevator_deg=1.8).A0
    glide = lateral.linear_model(vehicle, **cond, elevator_deg=1.8, flight_path_deg=-6.7).A0
    assert A_j[IPHI, IR] == pytest.approx(glide[IPHI, IR], abs=1e-9)
    assert abs(A_j[IPHI, IR] - level[IPHI, IR]) > 0.1
    np.testing.assert_allclose(A_j[IP : IR + 1], glide[IP : IR + 1], rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(A_j[IB, IP:], glide[IB, IP:], rtol=1e-4, atol=2e-5)

    def slow(A):
        return np.linalg.eigvals(A).real.max()

    assert slow(glide) == pytest.approx(slow(A_j), rel=2e-4)
    assert abs(slow(level) / slow(A_j) - 1.0) > 0.005


@pytest.mark.slow
def test_yaw_damper_gain_confirmed_in_jsbsim(low_fins):
    """With the roll hold alone (no interconnect, no sideslip feedback) the vehicle departs
    (LCDP < 0); the yaw-damper gain the lateral model says brings k to 0 at 1 Hz, scale 1, flown
    at 1.25 times in JSBSim, decays at the model's rate within 0.003 log10/s."""
    pytest.importorskip("jsbsim")
    import copy

    plain = copy.copy(low_fins)
    plain.sas = dict(low_fins.sas, sideslip_feedback_enabled=0.0, aileron_rudder_interconnect_enabled=0.0)
    lin = lateral.linear_model(plain, MACH, ALT_M, 1.0, elevator_deg=2.3)
    res = lateral.required_yaw_damper_gain(lin, 1.0, 1.0, gain_max=100.0)
    assert res.k_without > 1.0 and np.isfinite(res.gain)
    df = linearization.yaw_damper_jsbsim_check(plain, MACH, ALT_M, 1.0, 1.0, [1.25 * res.gain], duration_s=12.0)
    row = df.iloc[0]
    assert not row["diverged"]
    assert row["k_jsbsim"] < 0.0
    assert abs(row["k_jsbsim"] - row["k_lateral"]) <= 0.003, row.to_dict()


# ----------------------------------------------------------------------------- mechanism map
@pytest.mark.slow
def test_mechanism_map_categories_are_linear_mechanism_pointwise(low_fins, tmp_path):
    """Each cell of the (vectorised) map is linear_mechanism of the model built at that point
    alone; Mach 20 at 20 km (alpha 0) has a real root in the right half-plane (a static
    divergence the fluctuation has nothing to do with), Mach 10 is stable."""
    from hsv_jsbsim.plots.mechanism import save_mechanism_figure
    from hsv_jsbsim.stability.mechanism import MECHANISMS, linear_mechanism

    vehicle = low_fins
    ms, hs = [10.0, 20.0], [20000.0, 40000.0]
    ds = lateral.mechanism_map(vehicle, ms, hs, trim=False, freq_hz=1.0, scale=5.0)
    for i, m in enumerate(ms):
        for j, h in enumerate(hs):
            mod = lateral.linear_model(vehicle, m, h, 0.0, "full")
            lam = mod.eigenvalues()
            want = linear_mechanism(lam, float(mod.growth_rate(1.0, 5.0)))
            demand = float(lateral.surface_demand(vehicle, mod, 0.0).max())
            if want == "stable" and demand > 1.0:  # the response to 1 deg of sideslip hits a stop
                want = "control_saturation"
            assert ds["mechanism"].values[i, j] == want
            assert MECHANISMS[int(ds["mechanism_code"].values[i, j])] == want
            assert float(ds["k_unforced"].values[i, j]) == pytest.approx(np.max(lam.real) / np.log(10.0), rel=1e-9)
    assert ds["mechanism"].values[0, 0] in ("stable", "control_saturation")
    lam = lateral.linear_model(vehicle, 20.0, 20000.0, 0.0, "full").eigenvalues()
    top = lam[np.argmax(lam.real)]
    assert top.real > 0 and top.imag == 0.0
    assert ds["mechanism"].values[1, 0] == "static_divergence"
    assert not ds["trimmed"].values.any()
    png = save_mechanism_figure(ds, tmp_path / "m.png")
    assert png.stat().st_size > 5000
    table = lateral.mechanism_table(ds)
    assert len(table) == 4 and set(table["mechanism"]) <= set(MECHANISMS)


@pytest.mark.slow
def test_mechanism_map_uses_the_vertical_trim_where_it_exists(vehicle):
    """At 20 km Mach 10 the model sits at vertical_trim's alpha and elevator; at 60 km Mach 5
    no trim exists and the map says so (alpha_deg, elevator 0)."""
    from hsv_jsbsim.aero.components import build_default_components
    from hsv_jsbsim.stability.trim import vertical_trim

    ds = lateral.mechanism_map(vehicle, [5.0, 10.0], [20000.0, 60000.0], alpha_deg=1.5)
    al, el = vertical_trim(vehicle, build_default_components(vehicle), 20000.0, 10.0)
    assert bool(ds["trimmed"].values[1, 0])
    assert float(ds["alpha_deg"].values[1, 0]) == al and float(ds["elevator_deg"].values[1, 0]) == el
    assert not bool(ds["trimmed"].values[0, 1])
    assert float(ds["alpha_deg"].values[0, 1]) == 1.5 and float(ds["elevator_deg"].values[0, 1]) == 0.0
    one = lateral.linear_model(vehicle, 10.0, 20000.0, al, "full", elevator_deg=el)
    assert float(ds["k_unforced"].values[1, 0]) == pytest.approx(
        np.max(one.eigenvalues().real) / np.log(10.0), rel=1e-9
    )
