"""US Standard Atmosphere 1976: against JSBSim's own atmosphere and the standard's tables."""

import jsbsim
import numpy as np
import pytest

from hsv_jsbsim.aero.atmosphere import atmosphere, dynamic_pressure_Pa
from hsv_jsbsim.errors import InputError
from jsbsim_minimal import write_minimal_aircraft

FT = 0.3048
PSF = 47.88025898033584
SLUG_FT3 = 515.3788183931961


@pytest.fixture(scope="module")
def fdm(tmp_path_factory):
    root = write_minimal_aircraft(tmp_path_factory.mktemp("jsb"))
    exec_ = jsbsim.FGFDMExec(str(root))
    exec_.set_debug_level(0)
    assert exec_.load_model("testbody")
    return exec_


@pytest.mark.parametrize("altitude_km", [0, 11, 20, 32, 47, 50, 71, 80])
def test_agrees_with_jsbsim_within_0p1_percent(fdm, altitude_km):
    z = altitude_km * 1000.0
    fdm["ic/h-sl-ft"] = z / FT
    fdm.run_ic()
    ours = atmosphere(z)
    theirs = {
        "temperature_K": fdm["atmosphere/T-R"] * 5.0 / 9.0,
        "pressure_Pa": fdm["atmosphere/P-psf"] * PSF,
        "density_kg_m3": fdm["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
        "speed_of_sound_m_s": fdm["atmosphere/a-fps"] * FT,
    }
    for key, value in theirs.items():
        assert getattr(ours, key) == pytest.approx(value, rel=1e-3), key


# U.S. Standard Atmosphere 1976, Part 4 tables (geometric altitude): T [K], p [Pa], rho [kg/m^3],
# mu [Pa s]. Above 80 km the table's kinetic temperature includes the M/M0 correction, which
# this module (like JSBSim) omits, so it is compared there at 0.05 %.
TABLE = [
    (0.0, 288.150, 1.01325e5, 1.2250, 1.7894e-5),
    (11000.0, 216.774, 2.2700e4, 3.6480e-1, None),
    (20000.0, 216.650, 5.5293e3, 8.8910e-2, 1.4216e-5),
    (50000.0, 270.650, 7.9779e1, 1.0269e-3, 1.7037e-5),
    (86000.0, 186.87, 3.7338e-1, 6.958e-6, None),
]


@pytest.mark.parametrize("z, t, p, rho, mu", TABLE)
def test_standard_table_values(z, t, p, rho, mu):
    atm = atmosphere(z)
    assert atm.temperature_K == pytest.approx(t, rel=5e-4)
    assert atm.pressure_Pa == pytest.approx(p, rel=2e-4)
    assert atm.density_kg_m3 == pytest.approx(rho, rel=5e-4)
    if mu is not None:
        assert atm.dynamic_viscosity_Pa_s == pytest.approx(mu, rel=2e-4)


def test_vectorised_shapes_and_continuity():
    z = np.linspace(0.0, 86000.0, 8601).reshape(3, -1)
    atm = atmosphere(z)
    assert atm.pressure_Pa.shape == z.shape
    # pressure falls monotonically and is continuous across the layer boundaries
    p = atm.pressure_Pa.ravel()
    assert np.all(np.diff(p) < 0)
    assert np.max(np.abs(np.diff(np.log(p)))) < 2e-3


def test_dynamic_pressure_mach10_20km():
    # q = gamma/2 p M^2 = 0.7 * 5529.3 * 100
    assert dynamic_pressure_Pa(20000.0, 10.0) == pytest.approx(0.7 * 5529.31 * 100, rel=1e-4)


@pytest.mark.parametrize("bad", [-1.0, 86000.5, np.nan, np.inf])
def test_altitude_outside_range_raises(bad):
    with pytest.raises(InputError, match="altitude"):
        atmosphere(bad)
