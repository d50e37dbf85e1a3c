"""The fast paths of the aero database (issue 17) give the numbers of the code before them, bit
for bit: the pressure-only kernels against the full ones, the damping derivatives and the
database build against the pre-issue-17 code kept verbatim in tests/aero_reference.py, and
``facetflow.evaluate_grid`` against ``facetflow.evaluate`` on the broadcast grid.

Exact equality (``np.array_equal``, NaN equal to NaN) is asserted throughout: every fast path
performs, element by element, the same floating-point operations in the same order as its
reference and only leaves out repeated or unused ones.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import aero_reference as ref
from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import facetflow as ff
from hsv_jsbsim.aero import gasdynamics as gd
from hsv_jsbsim.io.files import DATA_DIR
from hsv_jsbsim.names import COEFFICIENTS, DAMPING_DERIVATIVES, STABILITY_DERIVATIVES
from hsv_jsbsim.vehicle.geometry import UnphysicalInertiaWarning, default_vehicle, load_vehicle

VEHICLE_FILES = sorted((DATA_DIR / "vehicles").glob("*.toml"))


@pytest.fixture(scope="module")
def vehicles():
    """The shipped vehicles (the default one, low fins, the paper's inertia): their control
    surfaces differ in position, cant and channel gains."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnphysicalInertiaWarning)  # htv2_paper_inertia, by design
        return [load_vehicle(f) for f in VEHICLE_FILES]


def _flow_sample(n=200_000, seed=3):
    """(Mach, theta, base) over every regime: attached and detached shocks, theta = 0, the
    Mach-wave limit, +-90 deg, expansions to vacuum, base facets windward and leeward."""
    rng = np.random.default_rng(seed)
    mach = np.concatenate([rng.uniform(1.0001, 30.0, n), [1.05, 5.0, 30.0, 10.0, 10.0, 10.0, 2.0]])
    theta = np.concatenate(
        [rng.uniform(-0.5 * np.pi, 0.5 * np.pi, n), [0.0, 1e-120, 0.5 * np.pi, -0.5 * np.pi, -0.0, 0.3, -1.2]]
    )
    base = np.zeros(mach.size, dtype=bool)
    base[::7] = True
    return mach, theta, base


@pytest.mark.parametrize("gamma", [1.4, 1.3])
def test_local_flow_and_local_pressure_equal_the_old_kernel(gamma):
    mach, theta, base = _flow_sample()
    old = ref.local_flow(mach, theta, base, gamma)
    new = ff.local_flow(mach, theta, base, gamma)
    assert set(old.regime.tolist()) == {ff.REGIME_SHOCK, ff.REGIME_NEWTONIAN, ff.REGIME_EXPANSION, ff.REGIME_BASE}
    assert (old.p_ratio == 0).any()  # some facets in vacuum
    for name in ("regime", "p_ratio", "rho_ratio", "T_ratio", "mach", "velocity_ratio"):
        assert np.array_equal(getattr(new, name), getattr(old, name), equal_nan=True), name
    assert np.array_equal(ff.local_pressure(mach, theta, base, gamma), old.p_ratio)
    # broadcasting and shapes as local_flow
    p2 = ff.local_pressure(mach[:6, None], np.stack([theta[:6], -theta[:6]], axis=1), False, gamma)
    assert p2.shape == (6, 2)
    assert np.array_equal(
        p2, ff.local_flow(mach[:6, None], np.stack([theta[:6], -theta[:6]], axis=1), False, gamma).p_ratio
    )


def test_pressure_only_gas_dynamics_equal_the_full_solutions():
    mach, theta, _ = _flow_sample()
    th = np.abs(theta)
    full = gd.oblique_shock(mach, th)
    p, attached = gd.oblique_shock_pressure(mach, th)
    assert not attached.all() and attached.any()
    assert np.array_equal(p, full.p_ratio, equal_nan=True) and np.array_equal(attached, full.attached)
    turn = 2.0 * th
    assert np.array_equal(gd.expansion_pressure(mach, turn), gd.expansion(mach, turn).p_ratio)
    assert gd.expansion_pressure(10.0, 0.1) == gd.expansion(10.0, 0.1).p_ratio
    with pytest.raises(ValueError, match="theta_rad"):
        gd.oblique_shock_pressure(5.0, -0.1)
    with pytest.raises(ValueError, match="turn_rad"):
        gd.expansion_pressure(5.0, -0.1)


@pytest.mark.parametrize(
    "mach, alpha_deg, beta_deg",
    [
        (np.linspace(5.0, 25.0, 5), np.linspace(-10.0, 20.0, 7), np.linspace(-10.0, 10.0, 5)),
        ([1.2, 3.0, 30.0], [-80.0, -30.0, 0.0, 45.0, 89.0], [-70.0, 0.0, 60.0]),
    ],
)
def test_damping_derivatives_equal_the_old_einsum_code(vehicles, mach, alpha_deg, beta_deg):
    m = np.asarray(mach)[:, None, None]
    a = np.radians(alpha_deg)[None, :, None]
    b = np.radians(beta_deg)[None, None, :]
    for vehicle in vehicles:
        old = ref.damping_derivatives(vehicle, m, a, b)
        new = ff.damping_derivatives(vehicle, m, a, b)
        assert old.keys() == new.keys()
        for name in old:
            assert np.array_equal(new[name], old[name]), (vehicle.name, name)
    # a scalar condition keeps its shape
    one = ff.damping_derivatives(default_vehicle(), 10.0, 0.1, 0.02)
    assert (
        np.shape(one["Cn_r"]) == ()
        and one["Cn_r"] == ref.damping_derivatives(default_vehicle(), 10.0, 0.1, 0.02)["Cn_r"]
    )


def _along(values, axis, ndim):
    shape = [1] * ndim
    shape[axis] = len(values)
    return np.asarray(values, dtype=float).reshape(shape)


GRIDS = [
    # the benchmark's axes, thinned: body and pitch rudders fixed, yaw rudders along "rudder"
    dict(
        mach=[5.0, 12.0, 25.0], alpha=[-10.0, 0.0, 8.0, 20.0], beta=[-10.0, -2.0, 0.0, 10.0], rudder=[-20.0, 0.0, 20.0]
    ),
    # every channel: the pitch rudders move with elevator and aileron, one of length 1; 60 deg
    # alpha detaches the windward shocks
    dict(
        mach=[6.0, 10.0, 22.0],
        alpha=[-4.0, 0.0, 8.0, 60.0],
        beta=[-3.0, 0.0, 5.0],
        aileron=[4.0],
        rudder=[-10.0, 0.0, 15.0],
        elevator=[-5.0, 0.0, 3.0],
    ),
    dict(mach=[10.0], alpha=[2.0], beta=[-1.0]),  # no channel, one condition
]


@pytest.mark.parametrize("grid", GRIDS, ids=["rudder", "all-channels", "single"])
def test_evaluate_grid_equals_evaluate_on_the_broadcast_grid(vehicles, grid):
    detaches = 60.0 in grid["alpha"]
    grid = dict(grid)
    mach, alpha, beta = grid.pop("mach"), np.radians(grid.pop("alpha")), np.radians(grid.pop("beta"))
    ndim = 3 + len(grid)
    for vehicle in vehicles:
        old = ff.evaluate(
            vehicle,
            _along(mach, 0, ndim),
            _along(alpha, 1, ndim),
            _along(beta, 2, ndim),
            channels_deg={c: _along(v, 3 + i, ndim) for i, (c, v) in enumerate(grid.items())},
            per_facet=True,
            derivatives=True,
        )
        new = ff.evaluate_grid(vehicle, mach, alpha, beta, channels_deg=grid, per_facet=True, derivatives=True)
        shape = (len(mach), len(alpha), len(beta), *(len(v) for v in grid.values()))
        assert new.n_detached == old.n_detached
        for name in ("CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"):
            assert getattr(new, name).shape == shape
            assert np.array_equal(getattr(new, name), np.broadcast_to(getattr(old, name), shape)), name
            for d in ("d_dalpha", "d_dbeta"):
                assert np.array_equal(getattr(new, d)[name], np.broadcast_to(getattr(old, d)[name], shape)), (d, name)
        for name in ("cp", "rho_ratio", "velocity_ratio", "mach_e"):
            assert np.array_equal(getattr(new, name), getattr(old, name)), name
        plain = ff.evaluate_grid(vehicle, mach, alpha, beta, channels_deg=grid)
        assert plain.cp is None and plain.d_dalpha is None
        assert np.array_equal(plain.Cn, new.Cn)
        assert (new.n_detached > 0) == detaches


def test_evaluate_grid_bad_input(vehicles):
    with pytest.raises(ValueError, match="alpha_rad must be a non-empty 1-D axis"):
        ff.evaluate_grid(vehicles[0], [10.0], [[0.0]], [0.0])
    with pytest.raises(ValueError, match="rudder deflection"):
        ff.evaluate_grid(vehicles[0], [10.0], [0.0], [0.0], channels_deg={"rudder": []})
    with pytest.raises(ValueError, match="mach"):
        ff.evaluate_grid(vehicles[0], [0.5], [0.0], [0.0])


@pytest.mark.parametrize(
    "grid, gamma, wall",
    [
        (
            dict(
                mach=np.linspace(5.0, 25.0, 7),
                alpha_deg=np.linspace(-10.0, 20.0, 11),
                beta_deg=np.linspace(-10.0, 10.0, 9),
                rudder=np.linspace(-20.0, 20.0, 5),
            ),
            1.4,
            1.0,
        ),
        (
            dict(
                mach=[6.0, 10.0, 22.0],
                alpha_deg=[-4.0, 0.0, 8.0, 60.0],
                beta_deg=[-3.0, 0.0, 2.0, 5.0],
                elevator=[-5.0, 0.0, 3.0],
                rudder=[-10.0, 0.0, 15.0],
            ),
            1.3,
            2.5,
        ),
    ],
    ids=["benchmark-axes", "gamma-1.3"],
)
def test_database_build_equals_the_old_code(vehicles, monkeypatch, grid, gamma, wall):
    grid = {k: np.asarray(v, dtype=float) for k, v in grid.items()}
    for vehicle in vehicles:
        ds = aerodb.build(vehicle, **grid, gamma=gamma, wall_temperature_ratio=wall)
        panels = ff.prepare(vehicle)
        channels = {k: v for k, v in grid.items() if k not in ("mach", "alpha_deg", "beta_deg")}
        with monkeypatch.context() as m:
            m.setattr(ff, "local_flow", ref.local_flow)  # ff.evaluate as it was
            out, n_detached = ref.evaluate_grid(
                panels, grid["mach"], grid["alpha_deg"], grid["beta_deg"], channels, gamma, wall, None
            )
        assert ds.attrs["n_detached"] == n_detached
        for name in (*COEFFICIENTS, *STABILITY_DERIVATIVES, *DAMPING_DERIVATIVES, "cp", "prms_over_qbar"):
            assert np.array_equal(ds[name].values, out[name]), (vehicle.name, name)
