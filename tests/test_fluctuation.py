"""Tests of hsv_jsbsim.prms.levels (steady part) and ``hsv prms plot``.

References: Laganelli's correlation evaluated by hand, the definition of the sound pressure
level, the flat-plate limit (a facet aligned with the flow sees the freestream), the paper's
observation that p_rms/qbar does not depend on altitude, the paper's a = N_beta/I_z, and finer
central differences for b.
"""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.aero import facetflow as ff
from hsv_jsbsim.aero.atmosphere import atmosphere
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.vehicle.geometry import default_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


def test_prms_formula_and_laganelli_factor():
    # the paper's Eq. 1: 0.003 rho V^2 / (1 + 0.13 M^2); e.g. rho 0.1, V 2000, M 6: 1200 / 5.68
    assert fluctuation.prms(0.1, 2000.0, 6.0) == pytest.approx(1200.0 / 5.68, rel=1e-14)
    # Laganelli F = 0.5 + (Tw/Te)(0.5 + 0.09 M^2) + 0.04 M^2; Tw/Te = 3, M = 5: 0.5 + 3 * 2.75 + 1
    assert fluctuation.laganelli_factor(5.0, 3.0) == pytest.approx(9.75, rel=1e-14)
    assert fluctuation.laganelli_factor(5.0) == pytest.approx(1 + 0.13 * 25, rel=1e-14)
    assert fluctuation.prms(0.2, 1000.0, 5.0, 3.0) == pytest.approx(0.006 * 0.5 * 0.2 * 1e6 / 9.75, rel=1e-14)
    # vacuum (rho 0, M inf) gives no fluctuation, without NaN
    assert fluctuation.prms(0.0, 3000.0, np.inf) == 0.0
    np.testing.assert_allclose(fluctuation.prms(np.array([1.0, 2.0]), 10.0, [0.0, 1.0]), [0.3, 0.6 / 1.13])


def test_spl_db():
    assert fluctuation.spl_db(20e-6) == pytest.approx(0.0, abs=1e-12)
    assert fluctuation.spl_db(1.0) == pytest.approx(93.979400086720, rel=1e-12)
    assert fluctuation.spl_db(200.0) == pytest.approx(140.0, abs=1e-9)
    assert fluctuation.spl_db(0.0) == -np.inf


def test_flat_facet_aligned_with_the_flow_sees_the_freestream(vehicle):
    """At alpha = beta = 0 the undeflected fins are parallel to the flow: p_rms/qbar there is
    Laganelli's flat-plate value 0.006/(1 + 0.13 M^2) with the freestream Mach number."""
    mach = np.array([5.0, 10.0, 20.0])
    fp = fluctuation.facet_prms(vehicle, mach, 20000.0)
    k = list(fp.facet_names).index("rudder_left_yaw+")
    np.testing.assert_allclose(fp.prms_over_qbar[:, k], 0.006 / (1 + 0.13 * mach**2), rtol=1e-12)


def test_prms_over_qbar_does_not_depend_on_altitude(vehicle):
    """The paper: "p_rms/qbar is identical at various heights according to the present formula"."""
    alts = np.array([10e3, 25e3, 40e3, 60e3, 80e3])
    fp = fluctuation.facet_prms(vehicle, 8.0, alts, 3.0, 2.0)
    ratio = fp.prms_Pa / fp.qbar_Pa[:, None]
    np.testing.assert_allclose(ratio, np.broadcast_to(ratio[0], ratio.shape), rtol=1e-12)
    q = 0.7 * atmosphere(alts).pressure_Pa * 64.0
    np.testing.assert_allclose(fp.qbar_Pa, q, rtol=1e-13)


def test_windward_lateral_face_fluctuates_more(vehicle):
    fp = fluctuation.facet_prms(vehicle, 10.0, 20000.0, 0.0, 3.0)  # wind from the right
    right, left = fp.surface_mean_Pa("ACD"), fp.surface_mean_Pa("ABD")
    assert right > left > 0


def test_mathieu_coefficients(vehicle):
    mc = fluctuation.mathieu_coefficients(vehicle, 10.0, np.array([20000.0, 50000.0]))
    inertia = vehicle.mass_properties().inertia
    assert mc.Ix == inertia[0, 0] and mc.Iz == inertia[2, 2]
    # weathercock-stable baseline, a > 0 at both altitudes (the paper's analysis needs it)
    assert np.all(mc.Cn_beta > 0) and np.all(mc.a > 0)
    np.testing.assert_allclose(mc.a, mc.N_beta0 / mc.Iz, rtol=1e-14)  # alpha_0 = 0
    # a scales with the dynamic pressure (coefficients do not depend on altitude)
    np.testing.assert_allclose(mc.a[0] / mc.a[1], mc.qbar_Pa[0] / mc.qbar_Pa[1], rtol=1e-12)
    # the fluctuating part has the sign of the steady one (windward face fluctuates more)
    assert np.all(mc.b > 0) and np.all(mc.N_betaf > 0)
    np.testing.assert_allclose(mc.natural_frequency_hz, np.sqrt(mc.a) / (2 * np.pi), rtol=1e-14)
    # the paper: N_beta = 469.6 N m/deg at 20 km, a = 68.1 1/s^2; the rudders were sized for it
    paper = {r["altitude_m"]: r for r in fluctuation.paper_mathieu_reference()}
    assert paper[20000.0]["N_beta_Nm_per_deg"] == pytest.approx(469.609, rel=1e-12)
    assert mc.a[0] == pytest.approx(paper[20000.0]["a_per_s2"], rel=0.05)
    # alpha_0 enters through L_beta: a = N_beta0/Iz - alpha0 L_beta0/Ix
    m5 = fluctuation.mathieu_coefficients(vehicle, 10.0, 20000.0, alpha_deg=5.0)
    a0 = np.radians(5.0)
    np.testing.assert_allclose(m5.a, m5.N_beta0 / m5.Iz - a0 * m5.L_beta0 / m5.Ix, rtol=1e-14)
    np.testing.assert_allclose(m5.b, m5.N_betaf / m5.Iz - a0 * m5.L_betaf / m5.Ix, rtol=1e-14)


def test_fluctuating_derivatives_match_a_finer_central_difference(vehicle):
    mc = fluctuation.mathieu_coefficients(vehicle, 12.0, 30000.0, alpha_deg=4.0)
    h = 2e-6
    fp = fluctuation.facet_prms(vehicle, 12.0, 30000.0, 4.0, np.degrees(np.array([h, -h])))
    mom = -np.einsum("bk,bk,bki->bi", fp.prms_Pa, fp.areas_m2, np.cross(fp.arms_m, fp.normals))
    np.testing.assert_allclose(mc.N_betaf, (mom[0, 2] - mom[1, 2]) / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(mc.L_betaf, (mom[0, 0] - mom[1, 0]) / (2 * h), rtol=1e-6)
    res = ff.evaluate(vehicle, 12.0, np.radians(4.0), np.array([h, -h]))
    np.testing.assert_allclose(mc.Cn_beta, (res.Cn[0] - res.Cn[1]) / (2 * h), rtol=1e-6)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda v: fluctuation.prms(-1.0, 10.0, 2.0), "rho"),
        (lambda v: fluctuation.prms(1.0, np.nan, 2.0), "velocity"),
        (lambda v: fluctuation.spl_db(-1.0), "prms"),
        (lambda v: fluctuation.mathieu_coefficients(v, 0.9, 20000.0), "mach"),
        (lambda v: fluctuation.mathieu_coefficients(v, 10.0, 100000.0), "altitude"),
        (lambda v: fluctuation.mathieu_coefficients(v, 10.0, 20000.0, alpha_deg=90.0), "alpha"),
        (lambda v: fluctuation.facet_prms(v, 10.0, 20000.0, beta_deg=np.inf), "beta"),
    ],
)
def test_bad_input(vehicle, call, match):
    with pytest.raises(InputError, match=match):
        call(vehicle)


@pytest.mark.slow
def test_cli_prms_plot(tmp_path):
    out_file = tmp_path / "fig3.png"
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(
            [
                "prms",
                "plot",
                "--out",
                str(out_file),
                "--mach",
                "5,10",
                "--altitude",
                "10000,30000",
                "--envelope-mach",
                "5:10:5",
                "--envelope-altitude",
                "10000,20000",
            ]
        )
    assert code == 0, err.getvalue()
    assert out_file.stat().st_size > 10000
    text = out.getvalue()
    assert "peak SPL" in text and "140 dB" in text
    # the printed value at Mach 5, 10 km is the SPL of the larger lateral-face p_rms there
    fp = fluctuation.facet_prms(default_vehicle(), 5.0, 10000.0)
    spl = fluctuation.spl_db(max(fp.surface_mean_Pa("ABD"), fp.surface_mean_Pa("ACD")))
    assert f"ours {spl:.1f} dB" in text


def test_cli_prms_plot_refuses_a_missing_output_folder_first(tmp_path):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(["prms", "plot", "--out", str(tmp_path / "nope" / "fig3.png")])
    assert code == 2 and out.getvalue() == ""
    assert err.getvalue().strip().splitlines() == [
        f"hsv: error: output folder {str(tmp_path / 'nope')!r} does not exist "
        f"(for {str(tmp_path / 'nope' / 'fig3.png')!r})"
    ]


def test_cli_prms_spl_prints_each_wall_model():
    from hsv_jsbsim.prms.levels import spl_by_wall_model

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(["prms", "spl", "--wall-temperature", "800"])
    assert code == 0, err.getvalue()
    text = out.getvalue()
    spl = spl_by_wall_model(default_vehicle(), 5.0, 10000.0, wall_temperatures_K=(800.0,))
    for label, key in (
        ("paper (Tw/Te = 1", "paper"),
        ("adiabatic (recovery", "adiabatic"),
        ("T_w = 800 K", "T_w = 800 K"),
    ):
        line = next(ln for ln in text.splitlines() if label in ln)
        assert f"{spl[key]:6.1f} dB" in line
    assert "140.0 dB" in text
    with redirect_stdout(io.StringIO()), redirect_stderr(err := io.StringIO()):
        assert cli.main(["prms", "spl", "--wall-temperature", "-5"]) == 2
    assert "--wall-temperature" in err.getvalue()
