"""The lateral maps computed in one batch against one point at a time (issue 17).

:func:`lateral.stability_maps` builds the linear models of a whole map at once (vectorised
trim-free derivatives, SAS schedule, Floquet kernel over the stack).  Here the same maps on a
subgrid of the default axes are rebuilt point by point -- one :func:`lateral.linear_model` per
(Mach, altitude), one Floquet solve per (point, scale) with the batch's step count -- and must
agree to 1e-10 relative (k near 0: 1e-12 absolute).
"""

from __future__ import annotations

import numpy as np
import pytest

from hsv_jsbsim.stability import lateral, mathieu
from hsv_jsbsim.vehicle.geometry import default_vehicle

ALTS = np.asarray(lateral.MAP_DEFAULTS["altitudes_m"])[::10]  # 5 of 41
SCALES = np.asarray(lateral.MAP_DEFAULTS["scales"])[::10]  # 5 of 41
MACHS = np.asarray(lateral.MAP_DEFAULTS["machs"])[::5]  # 5 of 21
M0 = float(lateral.MAP_DEFAULTS["mach"])


@pytest.fixture(scope="module")
def maps():
    veh = default_vehicle()
    return veh, lateral.stability_maps(veh, [1.0, 10.0], altitudes_m=ALTS, scales=SCALES, machs=MACHS)


def _close(got, ref):
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("freq_hz", [1.0, 10.0])
def test_altitude_scale_map_point_by_point(maps, freq_hz):
    veh, ds = maps
    batch = lateral.linear_model(veh, M0, ALTS, 0.0, "full")
    n = lateral.default_steps(*batch._stack(SCALES[:, None]), freq_hz)  # the batch's steps per period
    for i, h in enumerate(ALTS):
        one = lateral.linear_model(veh, M0, float(h), 0.0, "full")
        np.testing.assert_allclose(one.A0, batch.A0[i], rtol=1e-13, atol=1e-13)
        for j, s in enumerate(SCALES):
            k = float(one.growth_rate(freq_hz, float(s), steps_per_period=n))
            _close(float(ds["k_full_as"].sel(freq=freq_hz).values[i, j]), k)
            kp = float(mathieu.growth_rate(one.coefficients.a, s * one.coefficients.b, freq_hz))
            _close(float(ds["k_paper_as"].sel(freq=freq_hz).values[i, j]), kp)


@pytest.mark.parametrize("freq_hz", [1.0, 10.0])
def test_mach_altitude_map_point_by_point(maps, freq_hz):
    veh, ds = maps
    batch = lateral.linear_model(veh, MACHS[:, None], ALTS[None, :], 0.0, "full")
    n = lateral.default_steps(batch.A0, batch.A1, freq_hz)
    for i, m in enumerate(MACHS):
        for j, h in enumerate(ALTS):
            one = lateral.linear_model(veh, float(m), float(h), 0.0, "full")
            k = float(one.growth_rate(freq_hz, 1.0, steps_per_period=n))
            _close(float(ds["k_full_ma"].sel(freq=freq_hz).values[i, j]), k)
            assert float(ds["a_ma"].values[i, j]) == pytest.approx(float(one.coefficients.a), rel=1e-13)
