"""The fin fit's batched path (hsv_jsbsim.stability.fin_batch, issue 17) against the one-set-at-a-
time path it replaces: fin plates against ``ControlSurface.fin``, the target derivatives against
``fins.derivatives`` on the candidate vehicle, the residuals against ``_Problem.residuals_of``,
the Jacobian against scipy's own forward differences, and whole fits against
``fit_fins(..., _reference=True)`` (the old path: the candidate vehicle built for every
evaluation, ``least_squares(jac="2-point")``).

Tolerance: 1e-12 relative for the kernels (on the development machine they agree bit for bit);
whole fits to 1e-9, with the same number of evaluations (the same least_squares path)."""

import math
import warnings

import numpy as np
import pytest
from scipy.optimize._numdiff import approx_derivative

from hsv_jsbsim.io.files import data_path
from hsv_jsbsim.stability import fin_batch
from hsv_jsbsim.stability import fins as fit
from hsv_jsbsim.vehicle import fins as fingeo
from hsv_jsbsim.vehicle.geometry import ControlSurface, load_vehicle

YAW = "rudder_right_yaw"
MIRROR = {"rudder_left_yaw": YAW}
RTOL = 1e-12


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("htv2_like_low_fins")


def _random_params(rng, n, tip_zero_every=0):
    out = []
    for i in range(n):
        out.append(
            fingeo.FinParameters(
                x_m=float(rng.uniform(-3.6, -2.5)),
                y_m=float(rng.uniform(-0.4, 0.4)),
                z_m=float(rng.uniform(0.0, 0.3)),
                cant_deg=float(rng.uniform(-70, 70)),
                span_m=float(rng.uniform(0.1, 1.2)),
                root_chord_m=float(rng.uniform(0.2, 2.0)),
                tip_chord_m=0.0 if tip_zero_every and i % tip_zero_every == 0 else float(rng.uniform(0.05, 1.2)),
                le_sweep_deg=float(rng.uniform(-40, 60)),
                hinge_chord_fraction=float(rng.uniform(0, 1)),
            )
        )
    return out


def test_fin_plates_are_those_of_control_surface_fin():
    params = _random_params(np.random.default_rng(5), 200, tip_zero_every=17)
    plates = fin_batch.fin_plates(fin_batch.parameter_columns(params))
    assert len(plates) == 200
    for i, p in enumerate(params):
        cs = ControlSurface.fin(
            "f",
            root_leading_edge_m=[p.x_m, p.y_m, p.z_m],
            root_chord_m=p.root_chord_m,
            tip_chord_m=p.tip_chord_m,
            span_m=p.span_m,
            le_sweep_deg=p.le_sweep_deg,
            cant_deg=p.cant_deg,
            hinge_chord_fraction=p.hinge_chord_fraction,
        )
        np.testing.assert_allclose(plates.normal[i], cs.normal, rtol=RTOL, atol=1e-15)
        np.testing.assert_allclose(plates.centroid_m[i], cs.centroid_m, rtol=RTOL, atol=1e-15)
        np.testing.assert_allclose(plates.hinge_point_m[i], cs.hinge_point_m, rtol=RTOL, atol=1e-15)
        assert plates.area_m2[i] == pytest.approx(cs.area_m2, rel=RTOL)
        assert plates.min_x_m[i] == pytest.approx(float(np.min(cs.vertices_m[:, 0])), rel=RTOL)


def _all_quantity_targets():
    """Every quantity at several conditions, alpha != 0 among them (where the mirror fins'
    contributions cancel most)."""
    m, h, a = [6.0, 10.0, 15.0], [20000.0, 30000.0, 50000.0], [0.0, 2.0, -3.0]
    out = [fit.Target(q, m, h, a, value=1.0) for q in ("N_beta", "L_beta", "Cn_beta", "Cl_beta")]
    out.append(fit.Target("Cm_alpha", [8.0, 12.0], 20000.0, [1.0, 4.0], minimum=-1.0))
    out.append(fit.Target("N_beta", 10.0, 20000.0, 0.0, value=469.6))  # a second lateral block slice
    return out


@pytest.mark.parametrize("moving", [(YAW, "rudder_left_yaw"), ("rudder_left_yaw", "rudder_left_pitch")])
def test_target_flow_equals_derivatives_of_the_candidate_vehicle(vehicle, moving):
    targets = _all_quantity_targets()
    names = [c.name for c in vehicle.control_surfaces]
    assert all(n in names for n in moving)
    flow = fin_batch.TargetFlow(vehicle, targets, moving)
    rng = np.random.default_rng(11)
    sets = []
    for _ in range(6):
        base = {n: fingeo.fin_parameters(vehicle.control_surface(n)) for n in moving}
        sets.append(
            {
                n: p.with_values(
                    cant_deg=p.cant_deg + rng.uniform(-20, 20),
                    span_m=p.span_m * rng.uniform(0.7, 1.4),
                    root_chord_m=p.root_chord_m * rng.uniform(0.7, 1.4),
                    le_sweep_deg=p.le_sweep_deg + rng.uniform(-10, 10),
                )
                for n, p in base.items()
            }
        )
    plates = {n: fin_batch.fin_plates(fin_batch.parameter_columns([s[n] for s in sets])) for n in moving}
    got = flow.quantities(plates)
    for i, s in enumerate(sets):
        surfaces = [fingeo.build_fin(c, s[c.name]) if c.name in s else c for c in vehicle.control_surfaces]
        want = fit.derivatives(fingeo.with_control_surfaces(vehicle, surfaces), targets)
        for t, g, w in zip(targets, got, want, strict=True):
            np.testing.assert_allclose(g[i], w, rtol=RTOL, atol=RTOL * np.max(np.abs(w)), err_msg=t.label)


def test_batched_residuals_equal_the_one_set_path():
    spec = fit.load_fit_spec(data_path("vehicles", "targets", "paper_tables.toml"))
    for limit in (spec.max_overhang_m, 0.6):  # the penalty inactive and active
        problem = fit._Problem(spec.base_vehicle, spec.bounds, spec.mirror, spec.root_on, limit)
        batch = problem.residual_function(spec.targets)
        u = np.random.default_rng(2).uniform(0, 1, (12, len(problem.free)))
        u[0], u[1] = 0.0, 1.0
        thetas = problem.lo + u * (problem.hi - problem.lo)
        got = batch(thetas)
        want = np.array([problem.residuals_of(th, spec.targets) for th in thetas])
        np.testing.assert_allclose(got, want, rtol=RTOL, atol=RTOL * np.abs(want).max())
        if limit < 1.0:
            assert np.any(want[:, -1] > 0)  # some sets pay the overhang penalty
        # a batch row is the set evaluated alone
        np.testing.assert_array_equal(batch(thetas[3:4])[0], got[3])


@pytest.mark.parametrize("u", [[0.3, 0.7, 0.5], [0.0, 1.0, 0.5], [1.0 - 1e-7, 1e-9, 0.999999], [0.0, 0.0, 1.0]])
@pytest.mark.parametrize("m", [1, 4])
def test_forward_differences_are_scipys(u, m):
    rng = np.random.default_rng(0)
    a = rng.normal(size=(m, 3))

    def batch(us):
        # row by row the same operations whatever the batch (no matrix product over the rows)
        lin = us[:, :1] * a[:, 0] + us[:, 1:2] * a[:, 1] + us[:, 2:3] * a[:, 2]
        return np.sin(lin) + np.exp(0.3 * us[:, :1]) * us[:, 1:2] ** 2

    u = np.asarray(u)
    got = fit._forward_difference_jacobian(batch, u, fit.DIFF_STEP)

    def one(x):
        return batch(x[None, :])[0]

    want = approx_derivative(one, u, method="2-point", rel_step=fit.DIFF_STEP, f0=one(u), bounds=(0.0, 1.0))
    want = np.atleast_2d(want)
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=0)
    assert got.shape == want.shape and got.flags.f_contiguous == want.flags.f_contiguous


def _compare_fits(new, old):
    assert new.nfev == old.nfev
    assert new.cost == pytest.approx(old.cost, rel=1e-9, abs=1e-15)
    for name, p in old.parameters.items():
        for key in fingeo.FIN_PARAMETERS:
            assert getattr(new.parameters[name], key) == pytest.approx(getattr(p, key), abs=1e-9), (name, key)
    np.testing.assert_allclose(new.residuals["value"], old.residuals["value"], rtol=1e-9)
    assert new.active_bounds == old.active_bounds and new.met == old.met
    assert new.overhang_m == pytest.approx(old.overhang_m, abs=1e-9)


@pytest.mark.slow
def test_fit_equals_the_reference_path(vehicle):
    # the fit of tests/test_fins.py from a perturbed start (3 parameters, a mirror pair)
    targets = [
        fit.Target("N_beta", 10.0, 20000.0, 0.0, value=480.0),
        fit.Target("L_beta", 15.0, 30000.0, 2.0, value=300.0),
    ]
    bounds = {YAW: {"cant_deg": (-10.0, 40.0), "span_m": (0.3, 1.0), "root_chord_m": (0.4, 1.2)}}
    start = {(YAW, "cant_deg"): 25.0, (YAW, "span_m"): 0.55, (YAW, "root_chord_m"): 0.95}
    kw = dict(mirror=MIRROR, x0=start, n_starts=1, warn=False, max_nfev=40)
    _compare_fits(
        fit.fit_fins(vehicle, targets, bounds, **kw), fit.fit_fins(vehicle, targets, bounds, _reference=True, **kw)
    )


@pytest.mark.slow
def test_fit_with_bound_targets_cm_alpha_and_overhang_limit_equals_the_reference_path(vehicle):
    targets = [
        fit.Target("Cn_beta", [8.0, 10.0], 30000.0, 0.0, minimum=0.12, scale=0.01),
        fit.Target("Cm_alpha", 10.0, 30000.0, 2.0, maximum=-0.02, scale=0.01),
    ]
    bounds = {YAW: {"span_m": (0.3, 1.2), "le_sweep_deg": (10.0, 50.0)}}
    kw = dict(mirror=MIRROR, max_overhang_m=0.5, n_starts=2, warn=False, max_nfev=25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fit.UnreachableTargetWarning)
        new = fit.fit_fins(vehicle, targets, bounds, **kw)
        old = fit.fit_fins(vehicle, targets, bounds, _reference=True, **kw)
    _compare_fits(new, old)
    assert new.overhang_m == pytest.approx(0.5, abs=2e-3)


@pytest.mark.slow
def test_paper_tables_fit_and_tradeoff_equal_the_reference_path():
    """The docstring example's fit and two rows of its trade-off (root on the body, mirror pair,
    five parameters, the overhang penalty active), old path against new; the trade-off's fits
    stopped after 15 evaluations each (the reference path takes about a minute for the whole
    sweep), which still compares every step of their paths."""
    spec = fit.load_fit_spec(data_path("vehicles", "targets", "paper_tables.toml"))
    _compare_fits(spec.fit(), spec.fit(_reference=True))
    kw = dict(mirror=spec.mirror, root_on=spec.root_on, max_nfev=15)
    limits = (0.8, 1.2)
    new = fit.overhang_tradeoff(spec.base_vehicle, spec.targets, spec.bounds, limits, **kw)
    old = fit.overhang_tradeoff(spec.base_vehicle, spec.targets, spec.bounds, limits, _reference=True, **kw)
    assert list(new.columns) == list(old.columns)
    np.testing.assert_allclose(
        new.drop(columns="met").to_numpy(float), old.drop(columns="met").to_numpy(float), rtol=1e-9
    )
    assert new["met"].tolist() == old["met"].tolist()
    assert math.isfinite(new["rms_error_pct"].iloc[0])


@pytest.mark.parametrize("quiet", [False, True])
@pytest.mark.slow
def test_cli_shows_progress_over_the_tradeoff_fits_unless_quiet(tmp_path, capsys, quiet):
    from hsv_jsbsim import cli

    base = data_path("vehicles", "htv2_like_low_fins.toml").as_posix()
    path = tmp_path / "targets.toml"
    path.write_text(f'''base_vehicle = "{base}"
name = "fitted_test"
tradeoff_overhangs_m = [0.40, 0.60]
[[target]]
quantity = "N_beta"
mach = 10.0
altitude_m = 20000.0
value = 500.0
[[fin]]
name = "rudder_right_yaw"
mirrored_by = "rudder_left_yaw"
bounds = {{ span_m = [0.4, 0.9] }}
''')
    argv = ["vehicle", "fit", str(path), "--out", str(tmp_path / "fitted.toml")] + (["--quiet"] if quiet else [])
    assert cli.main(argv) == 0
    cap = capsys.readouterr()
    assert "trade-off (match error against overhang)" in cap.out
    if quiet:
        assert "trade-off fits" not in cap.err
    else:
        assert "trade-off fits: 100% 2/2" in cap.err
