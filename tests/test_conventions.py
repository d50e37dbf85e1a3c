"""The fluctuation conventions made explicit (issue 13, item 4), each against an independent
reference:

* the sine models' amplitude convention (``amplitude="peak"``: peak = p_rms, the paper's, the
  default; ``"rms"``: peak = sqrt(2) p_rms, equal rms with the broadband model), checked with
  numpy's own ``std`` of long records, and followed by the reduced-model predictions;
* the wall-temperature factor of Laganelli's correlation (``wall="paper"``: Tw/Te = 1;
  ``"adiabatic"``: the turbulent recovery temperature; ``wall_temperature_K``), checked against
  the flat-plate adiabatic-wall temperature written out here, pygasflow's isentropic total
  temperature (recovery factor 1), energy conservation for the edge temperature, and the
  paper's Eq. 1 written out here.
"""

import math

import numpy as np
import pytest

from hsv_jsbsim.aero import facetflow
from hsv_jsbsim.aero.atmosphere import atmosphere
from hsv_jsbsim.aero.laganelli import laganelli_factor, prms, spl_db, wall_temperature_ratio_of
from hsv_jsbsim.batch.study import parse_study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms import levels
from hsv_jsbsim.prms.signals import FluctuationSpec, synthesise
from hsv_jsbsim.vehicle.geometry import default_vehicle

# ------------------------------------------------------------------ amplitude convention
DT = 1e-3
N_LONG = 2_000_000  # 2000 s: 2000 whole periods of 1 Hz, and 2e5 correlation times of 10 ms


@pytest.fixture(scope="module")
def broadband_record():
    """A long point-sampled broadband record (g = p'/p_rms) with tau = 10 ms."""
    return synthesise({"model": "broadband", "tau_s": 0.01, "sampling": "point"}, N_LONG, DT, seed=2024)


def test_broadband_rms_is_p_rms(broadband_record):
    """The broadband modulation is p'(t)/p_rms: numpy's std of a long record is 1 (the standard
    error of the rms here is about 0.16 %)."""
    rms = float(np.std(broadband_record))
    print(f"broadband rms / p_rms = {rms:.5f}")
    assert rms == pytest.approx(1.0, rel=0.01)


@pytest.mark.parametrize("model", ["sine", "sine-additive"])
def test_sine_rms_convention_matches_broadband_rms_and_peak_convention_is_one_over_sqrt2(model, broadband_record):
    bb = float(np.std(broadband_record))
    base = {"model": model, "freq_hz": 1.0, "phase_rad": 0.4}
    rms = float(np.std(synthesise({**base, "amplitude": "rms"}, N_LONG, DT)))
    peak = float(np.std(synthesise({**base, "amplitude": "peak"}, N_LONG, DT)))
    default = float(np.std(synthesise(base, N_LONG, DT)))
    print(f"{model}: rms convention {rms:.5f}, peak convention {peak:.5f}, broadband {bb:.5f}")
    assert rms == pytest.approx(bb, rel=0.01)
    assert peak == pytest.approx(bb / math.sqrt(2.0), rel=0.01)
    assert default == peak  # the default is the paper's convention: numbers unchanged
    # the peak itself: sqrt(2) under "rms", 1 under "peak"
    assert np.max(synthesise({**base, "amplitude": "rms"}, 1000, DT)) == pytest.approx(math.sqrt(2.0), rel=1e-5)


def test_multi_sine_rms_convention_is_per_component():
    """Each component's rms is its relative amplitude under "rms" (orthogonal sines add in
    power): total rms sqrt(1 + 0.5^2); under "peak" that over sqrt(2)."""
    spec = {"model": "multi-sine", "freqs_hz": [1.0, 3.0], "amplitudes": [1.0, 0.5], "phases_rad": [0.0, 1.0]}
    n = 200_000  # 200 s: whole periods of both
    rms = float(np.std(synthesise({**spec, "amplitude": "rms"}, n, DT)))
    peak = float(np.std(synthesise(spec, n, DT)))
    assert rms == pytest.approx(math.sqrt(1.25), rel=1e-6)
    assert peak == pytest.approx(math.sqrt(1.25) / math.sqrt(2.0), rel=1e-6)


def test_spec_peak_scale():
    s = FluctuationSpec.from_dict({"model": "sine", "freq_hz": 1.0, "scale": 3.0, "amplitude": "rms"})
    assert s.peak_scale == pytest.approx(3.0 * math.sqrt(2.0), rel=1e-15)
    assert FluctuationSpec.from_dict({"model": "sine", "freq_hz": 1.0, "scale": 3.0}).peak_scale == 3.0
    # broadband has no peak: its rms is p_rms under either convention
    b = FluctuationSpec.from_dict({"model": "broadband", "scale": 3.0, "amplitude": "rms"})
    assert b.peak_scale == 3.0
    # the convention round-trips through the run's attrs (spec.__dict__)
    assert FluctuationSpec.from_dict({k: v for k, v in s.__dict__.items() if v not in ((), None)}) == s


def test_predictions_follow_the_amplitude_convention():
    """Under amplitude="rms" the Mathieu b of the predictions is sqrt(2) scale b: the predicted k
    equals the Floquet k of beta'' + (a + sqrt(2) scale b sin(2 pi f t)) beta = 0 computed here
    from a and b, and differs from the peak convention's (scale 25 at 20 km, Mach 10, 1 Hz is
    inside the first tongue only with the sqrt(2))."""
    from hsv_jsbsim.jsbsim.predictions import predicted_growth
    from hsv_jsbsim.stability import mathieu

    v = default_vehicle()
    base = {"model": "sine", "freq_hz": 1.0, "scale": 25.0}
    rms = predicted_growth(v, 20000.0, 10.0, 0.0, fluctuation={**base, "amplitude": "rms"}, assumptions="paper")
    peak = predicted_growth(v, 20000.0, 10.0, 0.0, fluctuation=base, assumptions="paper")
    a, b = rms["a_per_s2"], rms["b_per_s2"]
    k_expected = float(mathieu.growth_rate(a, math.sqrt(2.0) * 25.0 * b, 1.0))
    assert k_expected > 0.1 and peak["k_mathieu"] < 0.01
    assert rms["k_mathieu"] == pytest.approx(k_expected, rel=1e-9)
    same = predicted_growth(
        v, 20000.0, 10.0, 0.0, fluctuation={**base, "scale": 25.0 * math.sqrt(2.0)}, assumptions="paper"
    )
    assert rms["k_lateral"] == pytest.approx(same["k_lateral"], rel=1e-9, abs=1e-12)


@pytest.mark.slow
def test_jsbsim_injection_follows_the_amplitude_convention():
    """The moment JSBSim flies under amplitude="rms" at scale s is the one of the peak
    convention at scale sqrt(2) s (the injection multiplies synthesise's g by scale)."""
    from hsv_jsbsim.jsbsim.simulation import simulate

    v = default_vehicle()
    kw = dict(duration_s=0.5, assumptions="paper")
    a = simulate(
        v, 20000.0, 10.0, fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 2.0, "amplitude": "rms"}, **kw
    )
    b = simulate(v, 20000.0, 10.0, fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 2.0 * math.sqrt(2.0)}, **kw)
    assert np.max(np.abs(a["N_injected_Nm"])) > 1.0
    np.testing.assert_allclose(a["N_injected_Nm"], b["N_injected_Nm"], rtol=1e-12, atol=1e-12)
    assert a.attrs["fluctuation"]["amplitude"] == "rms"


def _study(fluct=""):
    text = f"""
[study]
name = "t"
seed = 1
{fluct}
"""
    import tomllib

    return parse_study(tomllib.loads(text))


def test_study_fluctuation_amplitude():
    st = _study('[fluctuation]\namplitude = "rms"')
    assert {s["fluctuation_amplitude"] for s in st.specs()} == {"rms"}
    default = _study()
    assert {s["fluctuation_amplitude"] for s in default.specs()} == {"peak"}
    # the default leaves the fingerprint of a study without the section; "rms" changes it
    assert _study('[fluctuation]\namplitude = "peak"').fingerprint() == default.fingerprint() != st.fingerprint()
    import json

    assert "fluctuation" not in json.loads(default.canonical())
    with pytest.raises(InputError, match=r"\[fluctuation\] amplitude"):
        _study('[fluctuation]\namplitude = "energy"')
    with pytest.raises(InputError, match="unknown key"):
        _study("[fluctuation]\nphase = 1.0")


# ------------------------------------------------------------------ wall temperature
GAMMA = 1.4
PRANDTL_AIR = 0.71


def test_adiabatic_wall_is_the_flat_plate_recovery_temperature():
    """T_aw/T_e = 1 + r (gamma - 1)/2 M^2 of a turbulent flat plate, r = Pr^(1/3) (Pr = 0.71),
    written out here; the code's r = 0.89 is Pr^(1/3) to 0.3 %."""
    mach = np.array([0.0, 1.0, 5.0, 10.0, 20.0])
    r = PRANDTL_AIR ** (1.0 / 3.0)
    expected = 1.0 + r * (GAMMA - 1.0) / 2.0 * mach**2
    got = wall_temperature_ratio_of(mach, wall="adiabatic")
    np.testing.assert_allclose(got, expected, rtol=3e-3)
    assert np.all(wall_temperature_ratio_of(mach, wall="paper") == 1.0)


def test_recovery_factor_one_is_pygasflows_total_temperature():
    """With r = 1 the adiabatic wall is at the total temperature: T0/T of pygasflow's
    isentropic relations."""
    isentropic = pytest.importorskip("pygasflow.isentropic")
    mach = np.array([0.5, 2.0, 5.0, 12.0])
    t_over_t0 = np.asarray(isentropic.temperature_ratio(mach, GAMMA), dtype=float)
    got = wall_temperature_ratio_of(mach, wall="adiabatic", recovery=1.0, gamma=GAMMA)
    np.testing.assert_allclose(got, 1.0 / t_over_t0, rtol=1e-12)


def test_prms_is_the_papers_eq1_and_laganellis_F():
    """Wei & Huang's Eq. 1 as printed (wei_huang_mathieu_hsv.tex, label ``prmse``)::

        p_{rms} = \\frac{0.003\\rho_e V_e^2}{1+ 0.13M_e^2},

    "where rho_e V_e^2/2 is local dynamic pressure and M_e is local Mach number" — the
    Tw/Te = 1 case of Laganelli, Martellucci & Shaw (1983),
    p_rms/q_e = 0.006/F, F = 0.5 + (Tw/Te)(0.5 + 0.09 M_e^2) + 0.04 M_e^2."""
    rho, v, m = 0.41, 1490.0, np.array([0.0, 2.0, 5.0, 9.0])
    eq1 = 0.003 * rho * v**2 / (1.0 + 0.13 * m**2)
    np.testing.assert_allclose(prms(rho, v, m), eq1, rtol=1e-14)
    np.testing.assert_allclose(prms(rho, v, m, wall="paper"), eq1, rtol=1e-14)
    taw = 1.0 + PRANDTL_AIR ** (1.0 / 3.0) * 0.2 * m**2
    f_hot = 0.5 + taw * (0.5 + 0.09 * m**2) + 0.04 * m**2
    np.testing.assert_allclose(prms(rho, v, m, wall="adiabatic"), 0.006 * (0.5 * rho * v**2) / f_hot, rtol=3e-3)
    # a given wall temperature: Tw/Te = 1000 K / 250 K = 4
    f4 = 0.5 + 4.0 * (0.5 + 0.09 * m**2) + 0.04 * m**2
    np.testing.assert_allclose(
        prms(rho, v, m, wall_temperature_K=1000.0, edge_temperature_K=250.0), 0.003 * rho * v**2 / f4, rtol=1e-14
    )
    np.testing.assert_allclose(laganelli_factor(m, 4.0), f4, rtol=1e-14)


def test_edge_temperature_conserves_total_enthalpy():
    """T_e of each attached facet equals T_inf (1 + 0.2 M_inf^2)/(1 + 0.2 M_e^2): the total
    temperature is the same through the shock or expansion (adiabatic, steady flow)."""
    vehicle = default_vehicle()
    m_inf = 5.0
    res = facetflow.evaluate(vehicle, m_inf, 0.0, 0.0, per_facet=True)
    t_inf = float(atmosphere(10000.0).temperature_K)
    ok = np.isfinite(res.mach_e) & (res.mach_e > 0)
    te = levels.edge_temperature_K(m_inf, t_inf, res.velocity_ratio, res.mach_e)
    expected = t_inf * (1.0 + 0.2 * m_inf**2) / (1.0 + 0.2 * res.mach_e**2)
    np.testing.assert_allclose(te[ok], expected[ok], rtol=1e-9)


def test_facet_prms_wall_models_at_mach5_10km():
    """On each lateral facet the p_rms ratio (adiabatic / paper) is F_paper / F_adiabatic with
    F written out here at the facet's edge Mach number; a given wall temperature divides by
    the facet's edge temperature from energy conservation (above)."""
    vehicle = default_vehicle()
    paper = levels.facet_prms(vehicle, 5.0, 10000.0)
    hot = levels.facet_prms(vehicle, 5.0, 10000.0, wall="adiabatic")
    given = levels.facet_prms(vehicle, 5.0, 10000.0, wall_temperature_K=1000.0)
    res = facetflow.evaluate(vehicle, 5.0, 0.0, 0.0, per_facet=True)
    side = np.isin(paper.facet_names, ["ABD", "ACD"])
    me = res.mach_e[side]
    f_paper = 1.0 + 0.13 * me**2
    f_hot = 0.5 + (1.0 + 0.89 * 0.2 * me**2) * (0.5 + 0.09 * me**2) + 0.04 * me**2
    np.testing.assert_allclose(hot.prms_Pa[side] / paper.prms_Pa[side], f_paper / f_hot, rtol=1e-12)
    te = float(atmosphere(10000.0).temperature_K) * (1.0 + 0.2 * 25.0) / (1.0 + 0.2 * me**2)
    f_given = 0.5 + (1000.0 / te) * (0.5 + 0.09 * me**2) + 0.04 * me**2
    np.testing.assert_allclose(given.prms_Pa[side] / paper.prms_Pa[side], f_paper / f_given, rtol=1e-9)


def test_spl_by_wall_model():
    """Eq. 1 as printed gives about 154 dB at Mach 5, 10 km on the lateral faces; the hot
    (recovery-temperature) wall lowers it by 10 log10 of the F ratio squared, to near the
    paper's 140 dB; a given T_w between T_e and T_aw lies between the two."""
    vehicle = default_vehicle()
    spl = levels.spl_by_wall_model(vehicle, 5.0, 10000.0, wall_temperatures_K=(600.0,))
    print({k: round(v, 2) for k, v in spl.items()})
    fp = levels.facet_prms(vehicle, 5.0, 10000.0)
    assert spl["paper"] == pytest.approx(float(max(spl_db(fp.surface_mean_Pa(s)) for s in ("ABD", "ACD"))), abs=1e-9)
    assert 150.0 < spl["paper"] < 158.0
    assert 136.0 < spl["adiabatic"] < 146.0
    assert spl["adiabatic"] < spl["T_w = 600 K"] < spl["paper"]


def test_mathieu_b_and_correlation_time_take_the_wall():
    """The hot wall divides every facet's p_rms by F_hot/F_paper (about 3.9 at M_e = 4.6, 13
    at M_e = 10) and makes that divisor grow with M_e, which the windward and leeward faces
    feel differently: b shrinks by more than the F ratio.  At Mach 10, 20 km the two faces'
    beta-gradients nearly cancel (b about -0.06 against the paper wall's +2.2 1/s^2)."""
    vehicle = default_vehicle()
    paper = levels.mathieu_coefficients(vehicle, 5.0, 10000.0)
    hot = levels.mathieu_coefficients(vehicle, 5.0, 10000.0, wall="adiabatic")
    assert hot.a == pytest.approx(float(paper.a), rel=1e-12)  # the steady part has no wall
    assert 0.0 < float(hot.b) < 0.5 * float(paper.b)
    p10 = levels.mathieu_coefficients(vehicle, 10.0, 20000.0)
    h10 = levels.mathieu_coefficients(vehicle, 10.0, 20000.0, wall="adiabatic")
    assert abs(float(h10.b)) < float(p10.b) / 13.0
    tau_p = levels.correlation_time_s(vehicle, 10.0, 20000.0)
    tau_h = levels.correlation_time_s(vehicle, 10.0, 20000.0, wall="adiabatic")
    assert np.all(tau_h > tau_p)  # F^1.433 grows and the hot wall thickens delta*


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"wall": "hot"}, "unknown wall model"),
        ({"wall": "adiabatic", "wall_temperature_ratio": 2.0}, "one way"),
        ({"wall_temperature_K": 300.0}, "edge_temperature_K"),
        ({"wall_temperature_K": -3.0, "edge_temperature_K": 250.0}, "wall_temperature_K"),
    ],
)
def test_bad_wall(kw, match):
    with pytest.raises(InputError, match=match):
        prms(1.0, 1000.0, 5.0, **kw)
