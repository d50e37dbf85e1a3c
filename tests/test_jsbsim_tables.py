"""The compact table text of the JSBSim aircraft (issue 17) gives JSBSim the same doubles as the
indented layout of earlier versions.

Independent references: Python's own float parser, JSBSim itself (its table reader ``FGTable``
and whole runs), and the component tables of the aero database.  JSBSim reads the aircraft's
tables at chosen points through a copy of the aircraft whose table lookups are free properties
(``hsv/test/...``, written from Python) instead of Mach, alpha, beta and the surface positions
(only the ``<independentVar>`` texts differ).
"""

from __future__ import annotations

import re

import jsbsim
import numpy as np
import pytest

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero.components import build_default_components, check_components
from hsv_jsbsim.io import jsbsim_xml
from hsv_jsbsim.jsbsim import aircraft as jm
from hsv_jsbsim.jsbsim.fdm import set_initial_conditions, set_integrators
from hsv_jsbsim.vehicle.geometry import default_vehicle
from jsbsim_minimal import write_minimal_aircraft

jsbsim.FGJSBBase().debug_lvl = 0

SMALL_GRID = {
    "mach": [8.0, 10.0, 12.0],
    "alpha_deg": [-2.5, 0.0, 2.5, 5.0],
    "beta_deg": [-2.0, -0.25, 0.0, 0.5, 2.0],
    "deflection_deg": [-10.0, 0.0, 3.0, 10.0],
}
COEFS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
_NUMBER = re.compile(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:e[-+]?\d+)?")
_INDEPENDENT_VAR = re.compile(r"(<independentVar[^>]*>)([^<]+)(</independentVar>)")


def _special_values():
    rng = np.random.default_rng(17)
    fixed = [0.0, -0.0, 1.0, -1.0, 10.0, -10.0, 0.5, -0.25, 0.1, 1e-5, -2.5e-7, 1e16, 1e22, 123.456]
    fixed += [5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -1.7976931348623157e308]
    randoms = rng.normal(size=400) * 10.0 ** rng.integers(-30, 30, size=400)
    return np.array(fixed + randoms.tolist() + np.nextafter(randoms, np.inf).tolist())


def test_compact_numbers_are_the_shortest_repr_without_redundant_characters():
    values = _special_values()
    compact = jsbsim_xml.fmt_array(values, compact=True)
    plain = jsbsim_xml.fmt_array(values)
    assert all(float(c) == v for c, v in zip(compact, values, strict=True))
    assert all(len(c) <= len(p) for c, p in zip(compact, plain, strict=True))
    assert compact[:14] == [
        "0",
        "0",
        "1",
        "-1",
        "10",
        "-10",
        ".5",
        "-.25",
        ".1",
        "1e-5",
        "-2.5e-7",
        "1e16",
        "1e22",
        "123.456",
    ]
    assert [jsbsim_xml.fmt_compact(v) for v in values[:30]] == compact[:30]
    with pytest.raises(ValueError, match="non-finite"):
        jsbsim_xml.fmt_array([1.0, np.nan], compact=True)


def test_jsbsim_reads_compact_numbers_exactly(tmp_path):
    """Each value as the first and last entry of a two-row table (JSBSim clamps beyond the ends
    and returns those entries untouched), in both layouts; breakpoints compact too (.5, -.25)."""
    values = _special_values()
    pairs = values.reshape(-1, 2)
    functions = []
    for compact in (True, False):
        for i, (lo, hi) in enumerate(pairs):
            fn = jsbsim_xml.table_function(
                f"hsv/test/f{int(compact)}-{i}", ["hsv/test/x"], [[-0.25, 0.5]], [lo, hi], 4, compact=compact
            )
            functions.append(fn)
    write_minimal_aircraft(tmp_path, "numbers", "\n".join(functions))
    fdm = jsbsim.FGFDMExec(str(tmp_path))
    fdm.set_debug_level(0)
    fdm["hsv/test/x"] = 0.0
    assert fdm.load_model("numbers")
    for compact in (True, False):
        for x, column in ((-1.0, 0), (1.0, 1)):
            fdm["hsv/test/x"] = x
            got = np.array([fdm[f"hsv/test/f{int(compact)}-{i}"] for i in range(len(pairs))])
            assert np.array_equal(got, pairs[:, column]), (compact, column)


def _free_lookups(text, vehicle):
    """The aircraft text with its table lookups on free properties; the properties."""
    subs = {
        "velocities/mach": "hsv/test/mach",
        "aero/alpha-deg": "hsv/test/alpha-deg",
        "aero/beta-deg": "hsv/test/beta-deg",
    }
    for s in vehicle.control_surfaces:
        subs[jm.surface_position_prop(s.name)] = f"hsv/test/{s.name}-pos-deg"
    used = set()

    def sub(m):
        prop = m.group(2).strip()
        if prop in subs:
            used.add(prop)
            return m.group(1) + subs[prop] + m.group(3)
        return m.group(0)

    out = _INDEPENDENT_VAR.sub(sub, text)
    assert used == set(subs)
    return out, subs


def _load_text(root, name, text, free_props=()):
    folder = root / "aircraft" / name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.xml").write_text(text)
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_debug_level(0)
    for prop in free_props:
        fdm[prop] = 0.0
    assert fdm.load_model(name), name
    return fdm


def _read_function(fdm, prop, lookups, point):
    for p, x in zip(lookups, point, strict=True):
        fdm[p] = float(x)
    return fdm[prop]


def _check_tables_in_jsbsim(tmp_path, vehicle, components, text, points_per_surface_table):
    """JSBSim's reading of every body and damping table at every grid point, and of each surface
    table at ``points_per_surface_table`` random grid points, against the component tables:
    equal to 1e-12 relative (JSBSim's lookup at a breakpoint is its interpolation formula with
    a factor 0 or 1; measured here, within 1e-15 of the table's values)."""
    axes, body, surfaces, damping = check_components(vehicle, components)
    free_text, subs = _free_lookups(text, vehicle)
    fdm = _load_text(tmp_path, vehicle.name, free_text, subs.values())
    look3 = [subs["velocities/mach"], subs["aero/alpha-deg"], subs["aero/beta-deg"]]
    grid3 = (axes["mach"], axes["alpha"], axes["beta"])
    tables = [(f"hsv/aero/{c}-body", look3, grid3, body[c]) for c in COEFS]
    tables += [(f"hsv/aero/{d}", look3, grid3, damping[d]) for d in damping]
    rng = np.random.default_rng(3)
    checked = 0
    for prop, lookups, grid, data in tables:
        scale = np.abs(data).max()
        for idx in np.ndindex(data.shape):
            got = _read_function(fdm, prop, lookups, [g[i] for g, i in zip(grid, idx, strict=True)])
            assert got == pytest.approx(data[idx], rel=1e-12, abs=1e-15 * scale), (prop, idx)
            checked += 1
    for s in vehicle.control_surfaces:
        lookups = [*look3, subs[jm.surface_position_prop(s.name)]]
        grid = (*grid3, axes["deflection"])
        for c in COEFS:
            data = surfaces[s.name][c]
            scale = np.abs(data).max()
            for _ in range(points_per_surface_table):
                idx = tuple(int(rng.integers(n)) for n in data.shape)
                got = _read_function(
                    fdm, f"hsv/aero/{c}-{s.name}", lookups, [g[i] for g, i in zip(grid, idx, strict=True)]
                )
                assert got == pytest.approx(data[idx], rel=1e-12, abs=1e-15 * scale), (s.name, c, idx)
                checked += 1
    return checked


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def components(vehicle):
    return aerodb.build_components(vehicle, altitude_m=20000.0, **SMALL_GRID)


def test_compact_and_indented_aircraft_hold_the_same_numbers(vehicle, components):
    compact = jm.aircraft_xml(vehicle, components)
    indented = jm.aircraft_xml(vehicle, components, compact_tables=False)
    assert len(compact) < 0.92 * len(indented)
    a = [float(x) for x in _NUMBER.findall(compact)]
    b = [float(x) for x in _NUMBER.findall(indented)]
    assert len(a) == len(b) > 10_000 and a == b
    # and nothing else differs than the numbers' spelling and the data lines' indentation
    assert [ln.strip() for ln in _NUMBER.sub("#", compact).splitlines()] == [
        ln.strip() for ln in _NUMBER.sub("#", indented).splitlines()
    ]
    assert compact == jm.aircraft_xml(vehicle, components, compact_tables=True)  # deterministic


def test_jsbsim_reads_the_compact_tables_as_the_database(tmp_path, vehicle, components):
    n = _check_tables_in_jsbsim(tmp_path, vehicle, components, jm.aircraft_xml(vehicle, components), 40)
    assert n > 1800


def test_jsbsim_evaluates_both_layouts_bit_for_bit_off_the_grid(tmp_path, vehicle, components):
    fdms = []
    for i, compact in enumerate((True, False)):
        text, subs = _free_lookups(jm.aircraft_xml(vehicle, components, compact_tables=compact), vehicle)
        fdms.append(_load_text(tmp_path / f"root{i}", vehicle.name, text, subs.values()))
    props = [f"hsv/aero/{c}-body" for c in COEFS]
    props += [f"hsv/aero/{c}-{s.name}" for c in COEFS for s in vehicle.control_surfaces]
    rng = np.random.default_rng(11)
    for _ in range(60):
        point = {p: rng.uniform(-12.0, 14.0) for p in subs.values()}  # inside and beyond the grid
        point[subs["velocities/mach"]] = rng.uniform(7.0, 13.0)
        values = []
        for fdm in fdms:
            for p, x in point.items():
                fdm[p] = x
            values.append([fdm[p] for p in props])
        assert values[0] == values[1]


def _run(fdm, steps):
    """A trimmed-ish run with a rudder step: the aero state each step (bitwise comparable)."""
    set_integrators(fdm)
    fdm.set_dt(1.0 / 240.0)
    set_initial_conditions(fdm, 20000.0, 10.0, 1.0, 0.5, 0.0)
    out = []
    watch = ("aero/alpha-deg", "aero/beta-deg", "velocities/p-rad_sec", "velocities/r-rad_sec", "velocities/mach")
    watch += tuple(jm.COEFFICIENT_PROPS[c] for c in COEFS)
    for k in range(steps):
        fdm[jm.CHANNEL_CMD_PROPS["rudder"]] = 2.0 if k >= 20 else 0.0
        fdm.run()
        out.append([fdm[p] for p in watch])
    return np.array(out)


def test_jsbsim_runs_on_both_layouts_are_identical(tmp_path, vehicle, components):
    runs = []
    for i, compact in enumerate((True, False)):
        root = tmp_path / f"root{i}"
        jm.write_files(jm.aircraft_files(vehicle, components, compact_tables=compact), root)
        runs.append(_run(jm.load_aircraft(root, vehicle.name), 480))
    assert np.all(np.isfinite(runs[0])) and np.ptp(runs[0][:, 1]) > 0.01  # the kick moved beta
    assert np.array_equal(runs[0], runs[1])


@pytest.mark.slow
def test_committed_aircraft_tables_read_by_jsbsim_equal_the_database(tmp_path, repo_root, vehicle):
    """The shipped aircraft itself (compact since issue 17): JSBSim's reading of its tables
    equals the default component database, and a run on it equals one on its indented twin."""
    components = build_default_components(vehicle)
    text = (repo_root / "aircraft" / vehicle.name / f"{vehicle.name}.xml").read_text()
    assert re.search(r"^[ \t]+[-.\d][-.\de ]*$", text, re.M) is None  # compact: no indented data line
    assert _check_tables_in_jsbsim(tmp_path / "free", vehicle, components, text, 60) > 9000
    runs = [_run(jm.load_aircraft(repo_root, vehicle.name), 240)]
    root = tmp_path / "indented"
    jm.write_files(jm.aircraft_files(vehicle, components, compact_tables=False), root)
    runs.append(_run(jm.load_aircraft(root, vehicle.name), 240))
    assert np.array_equal(runs[0], runs[1])
