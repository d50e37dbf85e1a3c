"""Fin design to target derivatives (issue 14 item 1): hsv_jsbsim.vehicle.fins (geometry) and
hsv_jsbsim.stability.fins (the fit), and ``hsv vehicle fit``."""

import math
import warnings

import numpy as np
import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import data_path
from hsv_jsbsim.prms.levels import mathieu_coefficients, paper_mathieu_reference
from hsv_jsbsim.stability import fins as fit
from hsv_jsbsim.vehicle import fins as fingeo
from hsv_jsbsim.vehicle.geometry import ControlSurface, default_vehicle, load_vehicle

YAW = "rudder_right_yaw"
MIRROR = {"rudder_left_yaw": YAW}
RAD = math.pi / 180.0


@pytest.fixture(scope="module")
def vehicle():
    """The 0.1 vehicle (preset htv2_like_low_fins): the fit's starting point, whose yaw fins the
    default's were fitted from (data/vehicles/targets/paper_tables.toml)."""
    return load_vehicle("htv2_like_low_fins")


# --------------------------------------------------------------------------------------
# geometry


def test_fin_parameters_invert_the_fin_constructor():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = dict(
            root_leading_edge_m=rng.uniform(-4, 0, 3),
            root_chord_m=rng.uniform(0.1, 2),
            tip_chord_m=rng.uniform(0.0, 1),
            span_m=rng.uniform(0.1, 1),
            le_sweep_deg=rng.uniform(-60, 60),
            cant_deg=rng.uniform(-80, 80),
            hinge_chord_fraction=rng.uniform(0, 1),
        )
        p = {k: (v if isinstance(v, np.ndarray) else float(v)) for k, v in p.items()}
        got = fingeo.fin_parameters(ControlSurface.fin("f", **p))
        assert got is not None
        np.testing.assert_allclose([got.x_m, got.y_m, got.z_m], p["root_leading_edge_m"], atol=1e-12)
        for key in ("root_chord_m", "tip_chord_m", "span_m", "le_sweep_deg", "cant_deg", "hinge_chord_fraction"):
            assert getattr(got, key) == pytest.approx(p[key], abs=1e-9), key


def test_a_non_fin_polygon_has_no_fin_parameters():
    plate = ControlSurface(
        "p",
        vertices_m=np.array([[0, 0, 0], [-1, 0.2, 0], [-1.2, 0.1, 0.0], [-0.1, -0.3, 0]], float),
        hinge_point_m=np.zeros(3),
        hinge_axis=np.array([1.0, 0, 0]),
        deflection_limits_deg=(-1, 1),
        channels={},
    )
    assert fingeo.fin_parameters(plate) is None


def test_overhang_of_the_default_yaw_fin_by_hand(vehicle):
    # root LE x = -3.3322, root chord 0.76; tip LE x = -3.3322 - 0.70 tan 30 deg, tip chord 0.44;
    # the base is at x = -3.73224: the tip trailing edge is the aftmost point.
    tip_te = -3.3322 - 0.70 * math.tan(math.radians(30.0)) - 0.44
    assert fingeo.overhang_m(vehicle, vehicle.control_surface(YAW)) == pytest.approx(-3.73224 - tip_te, abs=1e-9)


def test_lower_surface_plane_by_hand(vehicle):
    # ABC through A = (0, 0, 0) and B, C = (-3.73224, -+0.42545, 0.20968): z = -0.20968/3.73224 x
    assert fingeo.surface_plane_z_m(vehicle, "ABC", -3.0, 0.1) == pytest.approx(3.0 * 0.20968 / 3.73224, rel=1e-9)
    half = 0.42545 * 3.0 / 3.73224
    assert fingeo.on_planform(vehicle, -3.0, [half - 1e-3, half + 1e-3], "ABC").tolist() == [True, False]


# --------------------------------------------------------------------------------------
# the fit


def _targets_of(vehicle):
    """The vehicle's own derivatives at four conditions, as equality targets."""
    conds = [(10.0, 20000.0, 0.0), (6.0, 20000.0, 0.0), (15.0, 30000.0, 2.0)]
    m, h, a = (np.array(x) for x in zip(*conds, strict=True))
    mc = mathieu_coefficients(vehicle, m, h, a)
    out = []
    for i in range(len(conds)):
        out.append(fit.Target("N_beta", m[i], h[i], a[i], value=float(mc.N_beta0[i] * RAD)))
        out.append(fit.Target("L_beta", m[i], h[i], a[i], value=float(mc.L_beta0[i] * RAD)))
    return out


def test_fit_recovers_perturbed_fin_parameters(vehicle):
    targets = _targets_of(vehicle)
    true = fingeo.fin_parameters(vehicle.control_surface(YAW))
    bounds = {YAW: {"cant_deg": (-10.0, 40.0), "span_m": (0.3, 1.0), "root_chord_m": (0.4, 1.2)}}
    start = {(YAW, "cant_deg"): 25.0, (YAW, "span_m"): 0.55, (YAW, "root_chord_m"): 0.95}
    with warnings.catch_warnings():
        warnings.simplefilter("error", fit.UnreachableTargetWarning)
        res = fit.fit_fins(vehicle, targets, bounds, mirror=MIRROR, x0=start, n_starts=1)
    got = res.parameters[YAW]
    assert got.cant_deg == pytest.approx(true.cant_deg, abs=0.05)
    assert got.span_m == pytest.approx(true.span_m, rel=2e-3)
    assert got.root_chord_m == pytest.approx(true.root_chord_m, rel=2e-3)
    left = res.parameters["rudder_left_yaw"]
    assert (left.y_m, left.cant_deg) == pytest.approx((-got.y_m, -got.cant_deg))
    assert res.met and np.abs(res.residuals["error_pct"]).max() < 0.1
    assert res.active_bounds == []
    # fins are massless: the fitted vehicle keeps every mass property
    assert res.vehicle.mass_properties().mass == vehicle.mass_properties().mass


def test_bounds_lo_above_hi_is_an_input_error(vehicle):
    with pytest.raises(InputError, match=r"bounds\['rudder_right_yaw'\]\['span_m'\].*lo must be < hi"):
        fit.fit_fins(vehicle, _targets_of(vehicle)[:1], {YAW: {"span_m": (0.8, 0.4)}}, mirror=MIRROR)


def test_root_off_the_body_is_an_input_error(vehicle):
    # at x = -3.3322 the lower surface ends at |y| = 0.42545 * 3.3322 / 3.73224 = 0.380 m
    with pytest.raises(InputError, match=r"bounds\['rudder_right_yaw'\].*y_m.*root off the body"):
        fit.fit_fins(
            vehicle,
            _targets_of(vehicle)[:1],
            {YAW: {"y_m": (0.05, 0.39)}},
            mirror=MIRROR,
            root_on={YAW: "ABC", "rudder_left_yaw": "ABC"},
        )


def test_overlapping_fins_is_an_input_error(vehicle):
    # the right pitch fin's root is at y = 0.32 m, same x: a yaw-fin y range over it may overlap
    with pytest.raises(InputError, match=r"overlap.*rudder_right_yaw|rudder_right_yaw.*overlap"):
        fit.fit_fins(vehicle, _targets_of(vehicle)[:1], {YAW: {"y_m": (0.1, 0.35)}}, mirror=MIRROR)
    # a fin whose y range crosses its mirror's
    with pytest.raises(InputError, match="overlap"):
        fit.fit_fins(vehicle, _targets_of(vehicle)[:1], {YAW: {"y_m": (-0.1, 0.25)}}, mirror=MIRROR)


def test_unknown_parameter_and_mirror_with_bounds_are_input_errors(vehicle):
    t = _targets_of(vehicle)[:1]
    with pytest.raises(InputError, match="unknown fin parameter"):
        fit.fit_fins(vehicle, t, {YAW: {"chord": (0.1, 0.2)}})
    with pytest.raises(InputError, match="mirror"):
        fit.fit_fins(
            vehicle, t, {YAW: {"span_m": (0.3, 0.9)}, "rudder_left_yaw": {"span_m": (0.3, 0.9)}}, mirror=MIRROR
        )
    with pytest.raises(InputError, match="valid range"):
        fit.fit_fins(vehicle, t, {YAW: {"cant_deg": (-95.0, 10.0)}})


def test_unreachable_target_warns_and_returns_the_best_fit(vehicle):
    # ten times the present N_beta cannot be had from fins no larger than 0.8 m span
    n0 = float(mathieu_coefficients(vehicle, 10.0, 20000.0).N_beta0) * RAD
    target = [fit.Target("N_beta", 10.0, 20000.0, 0.0, value=10 * n0)]
    with pytest.warns(fit.UnreachableTargetWarning, match="not met") as rec:
        res = fit.fit_fins(vehicle, target, {YAW: {"span_m": (0.3, 0.8)}}, mirror=MIRROR, n_starts=1)
    assert "span_m at upper bound" in str(rec[0].message)
    assert not res.met
    assert res.parameters[YAW].span_m == pytest.approx(0.8)
    assert res.active_bounds == ["rudder_right_yaw.span_m at upper bound 0.8"]
    row = res.residuals.iloc[0]
    assert not row["met"] and -100 < row["error_pct"] < -50
    # the residual reported is the fitted vehicle's own N_beta
    assert row["value"] == pytest.approx(float(mathieu_coefficients(res.vehicle, 10.0, 20000.0).N_beta0) * RAD)


def test_bound_target_and_overhang_limit(vehicle):
    # Cn_beta >= 0.12 /rad at Mach 10 (the base vehicle has 0.050) needs a larger span than the
    # overhang limit 0.50 m (0.444 now) allows: the span stops where the tip reaches it.
    target = [fit.Target("Cn_beta", 10.0, 30000.0, 0.0, minimum=0.12, scale=0.01)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fit.UnreachableTargetWarning)
        res = fit.fit_fins(
            vehicle, target, {YAW: {"span_m": (0.3, 1.2)}}, mirror=MIRROR, max_overhang_m=0.5, n_starts=1
        )
    # overhang = base - tip TE = -3.73224 - (-3.3322 - span tan 30 - 0.44): at the limit 0.5 m
    span_at_limit = (0.5 + 3.73224 - 3.3322 - 0.44) / math.tan(math.radians(30.0))
    assert res.overhang_m == pytest.approx(0.5, abs=2e-3)
    assert res.parameters[YAW].span_m == pytest.approx(span_at_limit, abs=5e-3)
    assert "overhang at its limit 0.5 m" in res.active_bounds


# --------------------------------------------------------------------------------------
# the targets file and the command


def test_paper_targets_file_holds_the_papers_numbers():
    spec = fit.load_fit_spec(data_path("vehicles", "targets", "paper_tables.toml"))
    by = {(t.quantity, float(t.altitude_m[0])): t.value for t in spec.targets}
    for ref in paper_mathieu_reference():  # from the paper's Tables 1-2 (paper_tables.csv)
        h = ref["altitude_m"]
        # the tables' rounded L and N columns give the text's numbers to 0.1 %
        assert by[("N_beta", h)] == pytest.approx(ref["N_beta_Nm_per_deg"], rel=1e-3)
        assert by[("L_beta", h)] == pytest.approx(ref["L_beta_Nm_per_deg"], rel=1e-3)
    from hsv_jsbsim.report.paper import paper_numbers  # the text's numbers

    pn = paper_numbers()
    for h, n, l in zip(pn.altitudes_m, pn.N_beta_Nm_per_deg, pn.L_beta_Nm_per_deg, strict=True):
        assert (by[("N_beta", h)], by[("L_beta", h)]) == (n, l)


def _small_targets(tmp_path, value_n=500.0, extra=""):
    path = tmp_path / "targets.toml"
    base = data_path("vehicles", "htv2_like_low_fins.toml").as_posix()
    path.write_text(f'''base_vehicle = "{base}"
name = "fitted_test"
{extra}
[[target]]
quantity = "N_beta"
mach = 10.0
altitude_m = 20000.0
value = {value_n}
[[fin]]
name = "rudder_right_yaw"
mirrored_by = "rudder_left_yaw"
bounds = {{ span_m = [0.4, 0.9] }}
''')
    return path


def test_cli_writes_a_loadable_vehicle(tmp_path, capsys, vehicle):
    out = tmp_path / "fitted.toml"
    assert cli.main(["vehicle", "fit", str(_small_targets(tmp_path)), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "targets met: yes" in text
    v = load_vehicle(out)
    assert v.name == "fitted_test"
    # massless fins: the fresh file's trimesh mass properties equal the base's
    mp, mp0 = v.mass_properties(), vehicle.mass_properties()
    assert mp.mass == pytest.approx(mp0.mass, rel=1e-12)
    np.testing.assert_allclose(mp.inertia, mp0.inertia, rtol=1e-12, atol=1e-12)
    n = float(mathieu_coefficients(v, 10.0, 20000.0).N_beta0) * RAD
    assert n == pytest.approx(500.0, rel=1e-4)
    left, right = (fingeo.fin_parameters(v.control_surface(k)) for k in ("rudder_left_yaw", YAW))
    assert left.span_m == pytest.approx(right.span_m) and left.span_m != pytest.approx(0.7)
    assert (tmp_path / "fitted_fit.md").is_file()


def test_cli_unmet_targets_warn_and_exit_3(tmp_path, capsys):
    out = tmp_path / "fitted.toml"
    assert cli.main(["vehicle", "fit", str(_small_targets(tmp_path, 5000.0)), "--out", str(out)]) == 3
    cap = capsys.readouterr()
    assert "hsv: warning: fin fit:" in cap.err and "not met" in cap.err
    assert "NOT MET" in cap.out
    assert load_vehicle(out).name == "fitted_test"  # the best fit is still written


def test_cli_bad_bounds_is_one_line_exit_2(tmp_path, capsys):
    path = _small_targets(tmp_path)
    path.write_text(path.read_text().replace("span_m = [0.4, 0.9]", "span_m = [0.9, 0.4]"))
    assert cli.main(["vehicle", "fit", str(path), "--out", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hsv: error: ") and "span_m" in err and "lo must be < hi" in err


@pytest.mark.slow
def test_paper_tables_fit_meets_the_paper_within_the_overhang_limit():
    """The example targets: the four numbers are not all reachable (the facet flow's N(50 km)/N(20 km)
    is the dynamic-pressure ratio, 4 % above the paper's), so the best fit splits the error; the
    independent check of issue 14 (y = +-0.36 m, cant 34.7 deg inboard, span 0.37 m, chords
    1.60/0.93 m: N 465, L 512 at 20 km) is of the same kind of layout."""
    spec = fit.load_fit_spec(data_path("vehicles", "targets", "paper_tables.toml"))
    res = spec.fit()
    assert res.met
    assert np.abs(res.residuals["error_pct"]).max() < 2.5
    assert res.overhang_m <= spec.max_overhang_m + 1e-3
    p = res.parameters[YAW]
    assert p.cant_deg < -20.0  # leaning inboard, like the independent check's fins
    assert 0.3 < p.span_m < 0.45 and 1.4 < p.root_chord_m < 1.8
    # the default vehicle's yaw fins are this fit (rounded to 0.01 mm and 0.001 deg in its file)
    q = fingeo.fin_parameters(default_vehicle().control_surface(YAW))
    for key in ("y_m", "z_m", "cant_deg", "span_m", "root_chord_m", "tip_chord_m", "le_sweep_deg"):
        assert getattr(q, key) == pytest.approx(getattr(p, key), abs=2e-3), key


def test_default_vehicle_matches_the_papers_tables_within_5_percent():
    """Issue 14 item 2: the default's L_beta and N_beta at 20 and 50 km (Mach 10, alpha 0) within
    5 % of the paper's (the text after Table 2), by the facet-flow model (`hsv aero mathieu`)."""
    from hsv_jsbsim.report.paper import paper_numbers

    pn = paper_numbers()
    v = default_vehicle()
    for h, n, l in zip(pn.altitudes_m, pn.N_beta_Nm_per_deg, pn.L_beta_Nm_per_deg, strict=True):
        mc = mathieu_coefficients(v, 10.0, h)
        assert float(mc.N_beta0) * RAD == pytest.approx(n, rel=0.05), h
        assert float(mc.L_beta0) * RAD == pytest.approx(l, rel=0.05), h


@pytest.mark.slow
def test_cli_writes_the_tradeoff_table_and_figure(tmp_path, capsys):
    # N_beta 500 N m/deg needs a span of about 0.72 m, i.e. an overhang of about 0.455 m; under a
    # 0.40 m limit the fit cannot meet it (the tip trailing edge stops at the limit)
    path = _small_targets(tmp_path, extra="tradeoff_overhangs_m = [0.40, 0.60]")
    out = tmp_path / "fitted.toml"
    assert cli.main(["vehicle", "fit", str(path), "--out", str(out)]) == 0
    capsys.readouterr()
    import pandas as pd

    table = pd.read_csv(tmp_path / "fitted_tradeoff.csv")
    assert table["max_overhang_m"].tolist() == [0.40, 0.60]
    assert table["overhang_m"].iloc[0] == pytest.approx(0.40, abs=2e-3)
    assert bool(table["met"].iloc[1]) and abs(table["rms_error_pct"].iloc[1]) < 1e-3
    assert not bool(table["met"].iloc[0]) and table["rms_error_pct"].iloc[0] > 1.0
    assert (tmp_path / "fitted_tradeoff.png").stat().st_size > 1000
    assert "Trade-off" in (tmp_path / "fitted_fit.md").read_text()
