"""Flat-plate turbulent boundary layer and the Laganelli-Wolfe correlation time."""

import numpy as np
import pytest
from scipy.integrate import quad

from hsv_jsbsim.aero import boundary_layer as bl
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.levels import correlation_time_s
from hsv_jsbsim.vehicle.geometry import default_vehicle


def test_incompressible_displacement_ratio_is_one_eighth():
    # 1/7-power law: delta*/delta = 1 - 7/8 = 1/8 exactly
    assert bl.displacement_ratio(0.0, 1.0) == pytest.approx(1.0 / 8.0, rel=2e-4)


@pytest.mark.parametrize("mach, tw", [(2.0, 1.0), (6.0, 1.0), (10.0, 0.5), (10.0, 21.0)])
def test_compressible_displacement_ratio_against_adaptive_quadrature(mach, tw):
    taw = 1.0 + 0.89 * 0.2 * mach**2

    def integrand(eta):
        u = eta ** (1.0 / 7.0)
        return 1.0 - u / (tw + (taw - tw) * u - (taw - 1.0) * u * u)

    exact, _ = quad(integrand, 0.0, 1.0, epsabs=1e-13, limit=200)
    assert bl.displacement_ratio(mach, tw) == pytest.approx(exact, rel=5e-4)


def test_low_speed_flat_plate_thickness():
    # M_e -> 0, T_w = T_e: delta* = (1/8) 0.37 x Re_x^-0.2 with sea-level air properties
    rho, u, t, x = 1.225, 50.0, 288.15, 2.0
    mu = 1.458e-6 * t**1.5 / (t + 110.4)
    re = rho * u * x / mu
    expected = 0.125 * 0.37 * x * re**-0.2
    got = bl.displacement_thickness_m(x, rho, u, t, 1e-6, 1.0)
    assert got == pytest.approx(expected, rel=1e-3)


def test_bad_running_length():
    with pytest.raises(InputError, match="x_m"):
        bl.displacement_thickness_m(-1.0, 1.0, 100.0, 300.0, 0.5)


def test_correlation_time_scaling_with_altitude():
    """tau grows with altitude (thicker boundary layer at lower Reynolds number), and the two
    lateral faces agree at beta = 0 by symmetry."""
    v = default_vehicle()
    tau = correlation_time_s(v, 10.0, np.array([20000.0, 50000.0]))
    assert tau.shape == (2, 2)
    assert np.all(tau > 0)
    np.testing.assert_allclose(tau[:, 0], tau[:, 1], rtol=1e-12)
    assert tau[1, 0] > tau[0, 0]


def test_reference_temperature_is_eckerts_reference_enthalpy_form():
    # Eckert (1955): T* = 0.5 (T_w + T_e) + 0.22 (T_aw - T_e), T_aw from r = 0.89, gamma = 1.4;
    # the module's 0.039 M^2 is that coefficient (0.0392) rounded
    for mach, tw in ((0.0, 1.0), (3.0, 1.0), (10.0, 0.3), (20.0, 5.0)):
        taw = 1.0 + 0.89 * 0.2 * mach**2
        eckert = 0.5 * (tw + 1.0) + 0.22 * (taw - 1.0)
        assert bl.reference_temperature_ratio(mach, tw) == pytest.approx(eckert, rel=5e-3)


def test_correlation_time_on_flow_aligned_faces_uses_the_freestream_edge_state():
    """Side faces of a box at alpha = beta = 0 see the freestream itself: tau is then
    F(M_inf)^1.433 delta*/U_inf with delta* of a flat plate of the facet's running length,
    computed here by hand (adaptive quadrature for delta*/delta, Sutherland's law)."""
    import trimesh

    from hsv_jsbsim.aero.atmosphere import atmosphere
    from hsv_jsbsim.vehicle.geometry import Vehicle

    box = trimesh.creation.box(extents=(3.0, 1.0, 0.5))
    n = box.face_normals
    names = np.where(np.abs(n[:, 1]) > 0.9, "side", np.where(np.abs(n[:, 2]) > 0.9, "flat", "end"))
    v = Vehicle("box", box.vertices, box.faces, face_names=names)
    mach, alt = 8.0, 30000.0
    tau = correlation_time_s(v, mach, alt, surfaces=("side",))
    atm = atmosphere(alt)
    t, rho, a = float(atm.temperature_K), float(atm.density_kg_m3), float(atm.speed_of_sound_m_s)
    u = mach * a
    ts = t * (0.5 + 0.039 * mach**2 + 0.5)
    mu = 1.458e-6 * ts**1.5 / (ts + 110.4)
    taw = 1.0 + 0.89 * 0.2 * mach**2
    ratio, _ = quad(
        lambda e: 1.0 - e ** (1 / 7) / (1.0 + (taw - 1.0) * e ** (1 / 7) - (taw - 1.0) * e ** (2 / 7)),
        0.0,
        1.0,
        epsabs=1e-13,
        limit=200,
    )
    side = names == "side"
    x_run = 1.5 - box.triangles_center[side, 0]
    dstar = 0.37 * x_run * (rho * t / ts * u * x_run / mu) ** -0.2 * ratio
    f = 1.0 + 0.13 * mach**2
    area = box.area_faces[side]
    expected = np.sum(f**1.433 * dstar / u * area) / area.sum()
    assert float(tau[0]) == pytest.approx(expected, rel=1e-3)


def test_correlation_time_refuses_a_surface_without_boundary_layer():
    with pytest.raises(InputError, match="'BCD' has a facet without an attached boundary layer"):
        correlation_time_s(default_vehicle(), 10.0, 20000.0, surfaces=("BCD",))
    with pytest.raises(InputError, match="no body surface named 'XYZ'"):
        correlation_time_s(default_vehicle(), 10.0, 20000.0, surfaces=("XYZ",))
