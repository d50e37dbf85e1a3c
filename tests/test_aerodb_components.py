"""aerodb.build_components: body + per-surface parts add up to the whole-vehicle database."""

import numpy as np
import pytest

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.vehicle.geometry import default_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


def test_parts_add_up_to_build(vehicle):
    """Channel mixing applied to the parts gives build() at every channel setting (to rounding)."""
    grid = dict(mach=[8.0, 10.0], alpha_deg=[-2.0, 0.0, 3.0], beta_deg=[-2.0, 0.0, 4.0])
    comp = aerodb.build_components(vehicle, deflection_deg=np.arange(-15.0, 15.1, 5.0), **grid)
    full = aerodb.build(vehicle, elevator=[-5.0, 0.0], aileron=[0.0, 5.0], rudder=[-10.0, 0.0, 5.0], **grid)
    for e in (-5.0, 0.0):
        for a in (0.0, 5.0):
            for r in (-10.0, 0.0, 5.0):
                for k in aerodb.COMPONENT_COEFFICIENTS:
                    total = comp[f"body_{k}"].values.copy()
                    for i, s in enumerate(vehicle.control_surfaces):
                        d = float(s.surface_deflection_deg(elevator=e, aileron=a, rudder=r))
                        total += comp[f"surface_{k}"].isel(surface=i).sel(deflection=d).values
                    ref = full[k].sel(elevator=e, aileron=a, rudder=r).values
                    np.testing.assert_allclose(total, ref, rtol=1e-12, atol=1e-15, err_msg=k)
    for k in aerodb.DAMPING_DERIVATIVES:
        np.testing.assert_allclose(comp[k].values, full[k].values, rtol=1e-12, atol=1e-15)


def test_surface_at_zero_deflection_is_symmetric_pair(vehicle):
    """Mirror-image fins at zero deflection and beta = 0: equal CX, opposite CY."""
    comp = aerodb.build_components(vehicle, [10.0], [0.0], [0.0], [0.0])
    names = list(comp["surface"].values)
    left = comp.sel(surface="rudder_left_yaw")
    right = comp.sel(surface="rudder_right_yaw")
    assert "rudder_left_yaw" in names
    assert float(left.surface_CX.squeeze()) == pytest.approx(float(right.surface_CX.squeeze()), rel=1e-12)
    assert float(left.surface_CY.squeeze()) == pytest.approx(-float(right.surface_CY.squeeze()), rel=1e-12, abs=1e-15)


def test_deflection_outside_limits_raises(vehicle):
    with pytest.raises(InputError, match=r"deflection_deg = 30\.0"):
        aerodb.build_components(vehicle, [10.0], [0.0], [0.0], [0.0, 30.0])
