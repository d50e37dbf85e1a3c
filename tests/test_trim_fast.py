"""StaticAero's stacked multilinear interpolation (issue 17) against scipy's RegularGridInterpolator.

The oracle is built here from the same tables (check_components), one interpolator per
coefficient and surface, as StaticAero did before: the values agree to rounding, in the cells,
on the breakpoints, at the edges and where the lookups are clamped.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from hsv_jsbsim.aero.components import build_default_components, channel_limits, check_components
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS
from hsv_jsbsim.stability.trim import StaticAero, _lift_needed, vertical_trim_grid
from hsv_jsbsim.vehicle.geometry import default_vehicle


@pytest.fixture(scope="module")
def setup():
    veh = default_vehicle()
    comp = build_default_components(veh)
    return veh, comp, StaticAero(veh, comp)


def rgi_static(veh, comp, mach, alpha, beta, **channels):
    """The former StaticAero: one RegularGridInterpolator per coefficient and surface."""
    ax, body, surfaces, _ = check_components(veh, comp)
    grid3 = (ax["mach"], ax["alpha"], ax["beta"])
    arrays = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (mach, alpha, beta)),
        *(np.asarray(channels.get(c, 0.0), dtype=float) for c in CHANNELS),
    )
    m, a, b = arrays[:3]
    pts3 = np.stack([np.clip(x, ax[k][0], ax[k][-1]).ravel() for x, k in ((m, "mach"), (a, "alpha"), (b, "beta"))], -1)
    chans = {}
    for c, v in zip(CHANNELS, arrays[3:], strict=True):
        lim = channel_limits(veh, c)
        chans[c] = np.clip(v, *lim) if lim is not None else v
    out = {c: RegularGridInterpolator(grid3, body[c])(pts3) for c in BODY_COEFFICIENTS}
    for s in veh.control_surfaces:
        d = np.clip(s.surface_deflection_deg(**chans), *s.deflection_limits_deg)
        d = np.clip(np.broadcast_to(d, m.shape), ax["deflection"][0], ax["deflection"][-1]).ravel()
        pts4 = np.concatenate([pts3, d[:, None]], axis=-1)
        for c in BODY_COEFFICIENTS:
            out[c] = out[c] + RegularGridInterpolator((*grid3, ax["deflection"]), surfaces[s.name][c])(pts4)
    return {c: v.reshape(m.shape) for c, v in out.items()}


def test_static_aero_matches_regular_grid_interpolator(setup):
    veh, comp, sa = setup
    ax = sa.axes
    rng = np.random.default_rng(5)
    n = 400
    # inside, beyond the edges (clamped), and exactly on breakpoints
    mach = np.r_[rng.uniform(3.0, 27.0, n), ax["mach"]]
    alpha = np.r_[rng.uniform(-12.0, 22.0, n), rng.choice(ax["alpha"], ax["mach"].size)]
    beta = np.r_[rng.uniform(-6.0, 6.0, n), rng.choice(ax["beta"], ax["mach"].size)]
    chans = {c: np.r_[rng.uniform(-40.0, 40.0, n), np.zeros(ax["mach"].size)] for c in CHANNELS}
    got = sa(mach, alpha, beta, **chans)
    ref = rgi_static(veh, comp, mach, alpha, beta, **chans)
    for c in BODY_COEFFICIENTS:
        scale = np.abs(ref[c]).max()
        np.testing.assert_allclose(got[c], ref[c], rtol=0, atol=1e-13 * scale, err_msg=c)


def test_static_aero_broadcasts_and_keeps_scalar_shape(setup):
    _, _, sa = setup
    out = sa(np.array([6.0, 10.0])[:, None], np.array([0.0, 2.0, 5.0]), 0.5, elevator=3.0)
    assert all(v.shape == (2, 3) for v in out.values())
    one = sa(10.0, 5.0, 0.5, elevator=3.0)
    assert all(np.ndim(v) == 0 for v in one.values())
    for c in BODY_COEFFICIENTS:
        assert float(one[c]) == pytest.approx(float(out[c][1, 2]), rel=1e-14, abs=1e-16)


def test_vertical_trim_grid_meets_its_equations(setup):
    # the trims found with the fast tables balance lift and pitch on the reference tables too
    veh, comp, _ = setup
    H, M = np.meshgrid([20000.0, 35000.0, 60000.0], [5.0, 10.0, 25.0], indexing="ij")
    alpha, elev, _, _ = vertical_trim_grid(veh, comp, H, M)
    ok = np.isfinite(alpha)
    assert ok.sum() >= 5
    c = rgi_static(veh, comp, M[ok], alpha[ok], 0.0, elevator=elev[ok])
    al = np.radians(alpha[ok])
    cl = c["CX"] * np.sin(al) - c["CZ"] * np.cos(al)
    need = _lift_needed(veh, H[ok], M[ok])
    assert np.all(np.abs(cl - need) <= 1.001e-6 * np.maximum(1.0, np.abs(need)))
    assert np.all(np.abs(c["Cm"]) <= 1.001e-7)
