"""The generated JSBSim aircraft read back through JSBSim itself.

Independent references: the facet-flow database (``aerodb.build`` at channel deflections, and
``scipy.interpolate.RegularGridInterpolator`` over the component tables off the grid), the
vehicle's mass properties with the exact foot/pound/slug definitions, Euler's rigid-body
equations for the response to an injected moment, and the documented SAS laws.
"""

from __future__ import annotations

import math
import re

import jsbsim
import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.cli import main as hsv_main
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim import aircraft as jm
from hsv_jsbsim.jsbsim.fdm import set_initial_conditions
from hsv_jsbsim.units import PSF_PA
from hsv_jsbsim.vehicle.geometry import Vehicle, default_vehicle, load_vehicle

jsbsim.FGJSBBase().debug_lvl = 0

FT = 0.3048
SLUG_KG = 0.45359237 * 9.80665 / FT  # exact definitions, written out independently of the module
SMALL_GRID = {
    "mach": [8.0, 10.0, 12.0],
    "alpha_deg": [-2.5, 0.0, 2.5, 5.0],
    "beta_deg": [-2.0, -1.0, 0.0, 1.0, 2.0],
    "deflection_deg": [-10.0, 0.0, 10.0],
}
COEFS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def components(vehicle):
    return aerodb.build_components(vehicle, altitude_m=20000.0, **SMALL_GRID)


@pytest.fixture(scope="module")
def root(tmp_path_factory, vehicle, components):
    root = tmp_path_factory.mktemp("jsbsim_root")
    jm.write_aircraft(vehicle, components, root)
    jm.write_aircraft(vehicle, components, root, ixz_zero=True)
    return root


@pytest.fixture(scope="module")
def fdm(root, vehicle):
    return jm.load_aircraft(root, vehicle.name)


@pytest.fixture(scope="module")
def low_fins():
    """The 0.1 vehicle (preset htv2_like_low_fins): it flies the hand-tuned lateral laws (roll hold,
    yaw damper, sideslip feedback, interconnect, 1/qbar schedule) whose JSBSim implementation the
    SAS tests below check; the default flies the scheduled LQR (test_lqr_law_is_the_schedules)."""
    return load_vehicle("htv2_like_low_fins")


@pytest.fixture(scope="module")
def low_fins_fdm(tmp_path_factory, low_fins):
    root = tmp_path_factory.mktemp("jsbsim_low_fins")
    jm.write_aircraft(low_fins, aerodb.build_components(low_fins, altitude_m=20000.0, **SMALL_GRID), root)
    return jm.load_aircraft(root, low_fins.name)


def set_state(
    fdm,
    mach,
    alpha_deg,
    beta_deg,
    altitude_m=20000.0,
    channels=None,
    rates=(0.0, 0.0, 0.0),
    phi_deg=0.0,
    sas=False,
    lqr=False,
):
    """Controls, switches and injection zeroed, then the initial conditions through the package's
    one writer (:func:`hsv_jsbsim.jsbsim.fdm.set_initial_conditions`, JSBSim's order)."""
    for prop in (*jm.INJECTED_MOMENT_PROPS.values(), *jm.INJECTED_FORCE_PROPS.values()):
        fdm[prop] = 0.0
    for key in (
        "roll_hold_enabled",
        "yaw_damper_enabled",
        "sideslip_feedback_enabled",
        "aileron_rudder_interconnect_enabled",
    ):
        fdm[jm.SAS_PROPS[key]] = 1.0 if sas else 0.0
    for key in ("lqr_schedule_enabled", "pitch_schedule_enabled"):  # the scheduled laws, where the aircraft has them
        if fdm.get_property_manager().hasNode(jm.SAS_PROPS[key]):
            fdm[jm.SAS_PROPS[key]] = 1.0 if lqr else 0.0
    for c in jm.CHANNELS:
        fdm[jm.CHANNEL_CMD_PROPS[c]] = float((channels or {}).get(c, 0.0))
    p, q, r = rates
    set_initial_conditions(fdm, altitude_m, mach, alpha_deg, beta_deg, q, phi_deg=phi_deg, p_rad_s=p, r_rad_s=r)


def jsbsim_coefficients(fdm):
    """JSBSim's own aero forces and moments divided by qbar S (b, c)."""
    qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
    b, c = fdm["metrics/bw-ft"], fdm["metrics/cbarw-ft"]
    return {
        "CX": fdm["forces/fbx-aero-lbs"] / qs,
        "CY": fdm["forces/fby-aero-lbs"] / qs,
        "CZ": fdm["forces/fbz-aero-lbs"] / qs,
        "Cl": fdm["moments/l-aero-lbsft"] / (qs * b),
        "Cm": fdm["moments/m-aero-lbsft"] / (qs * c),
        "Cn": fdm["moments/n-aero-lbsft"] / (qs * b),
    }


# Channel settings whose surface deflections (left pitch = -e - a, right pitch = e - a, yaw = r)
# all fall on the deflection grid.
GRID_CHANNELS = [
    {"elevator": 0.0, "aileron": 0.0, "rudder": 0.0},
    {"elevator": 0.0, "aileron": 10.0, "rudder": -10.0},
    {"elevator": 10.0, "aileron": 0.0, "rudder": 10.0},
    {"elevator": -5.0, "aileron": 5.0, "rudder": 0.0},
]


@pytest.mark.parametrize("channels", GRID_CHANNELS)
def test_grid_points_equal_the_database(fdm, vehicle, channels):
    points = [(10.0, 0.0, 0.0), (8.0, 2.5, 1.0), (12.0, -2.5, -2.0), (10.0, 5.0, 2.0)]
    for mach, alpha, beta in points:
        set_state(fdm, mach, alpha, beta, channels=channels)
        ref = aerodb.build(
            vehicle,
            mach=[mach],
            alpha_deg=[alpha],
            beta_deg=[beta],
            altitude_m=20000.0,
            **{k: [v] for k, v in channels.items()},
        )
        forces = jsbsim_coefficients(fdm)
        for c in COEFS:
            expected = float(ref[c].values.ravel()[0])
            assert fdm[jm.COEFFICIENT_PROPS[c]] == pytest.approx(expected, rel=1e-9, abs=1e-12), (c, mach, alpha, beta)
            assert forces[c] == pytest.approx(expected, rel=1e-9, abs=1e-12), (c, mach, alpha, beta)


def _interpolated(components, vehicle, mach, alpha, beta, channels):
    grid3 = tuple(np.asarray(components[k].values, float) for k in ("mach", "alpha", "beta"))
    defl = np.asarray(components["deflection"].values, float)
    pt3 = np.array([mach, alpha, beta])
    out = {}
    for c in COEFS:
        body = components[f"body_{c}"].transpose("mach", "alpha", "beta").values
        total = RegularGridInterpolator(grid3, body)(pt3)[0]
        for s in vehicle.control_surfaces:
            d = sum(g * channels.get(ch, 0.0) for ch, g in s.channels.items())
            tab = components[f"surface_{c}"].sel(surface=s.name).transpose("mach", "alpha", "beta", "deflection").values
            total += RegularGridInterpolator((*grid3, defl), tab)(np.append(pt3, d))[0]
        out[c] = total
    return out


def test_off_grid_equals_multilinear_interpolation(fdm, vehicle, components):
    rng = np.random.default_rng(20260514)
    for _ in range(12):
        mach, alpha, beta = rng.uniform(8.0, 12.0), rng.uniform(-2.5, 5.0), rng.uniform(-2.0, 2.0)
        ch = {"elevator": rng.uniform(-4.5, 4.5), "aileron": rng.uniform(-4.5, 4.5), "rudder": rng.uniform(-9.0, 9.0)}
        set_state(fdm, mach, alpha, beta, channels=ch)
        # interpolate at JSBSim's own state (it reproduces alpha, beta, Mach to ~1e-15)
        ref = _interpolated(
            components, vehicle, fdm["velocities/mach"], fdm["aero/alpha-deg"], fdm["aero/beta-deg"], ch
        )
        forces = jsbsim_coefficients(fdm)
        for c in COEFS:
            assert forces[c] == pytest.approx(ref[c], rel=1e-9, abs=1e-12), (c, mach, alpha, beta, ch)


def test_damping_terms_and_paper_switches(fdm, vehicle, components):
    rates = (0.3, -0.2, 0.25)
    mach, alpha, beta = 10.0, 2.5, 1.0
    set_state(fdm, mach, alpha, beta, rates=rates)
    p, q, r = (fdm[f"velocities/{x}-aero-rad_sec"] for x in "pqr")
    v = fdm["velocities/vt-fps"] * FT
    hb, hc = vehicle.b_ref_m / (2 * v), vehicle.c_ref_m / (2 * v)
    d = {
        k: float(components[k].sel(mach=mach, alpha=alpha, beta=beta))
        for k in ("Cl_p", "Cl_r", "Cn_p", "Cn_r", "CY_p", "CY_r", "Cm_q", "CZ_q", "CX_q")
    }
    static = {c: fdm[jm.COEFFICIENT_PROPS[c]] for c in COEFS}
    expected = {
        "CX": static["CX"] + d["CX_q"] * q * hc,
        "CY": static["CY"] + (d["CY_p"] * p + d["CY_r"] * r) * hb,
        "CZ": static["CZ"] + d["CZ_q"] * q * hc,
        "Cl": static["Cl"] + (d["Cl_p"] * p + d["Cl_r"] * r) * hb,
        "Cm": static["Cm"] + d["Cm_q"] * q * hc,
        "Cn": static["Cn"] + (d["Cn_p"] * p + d["Cn_r"] * r) * hb,
    }
    got = jsbsim_coefficients(fdm)
    for c in COEFS:
        assert got[c] == pytest.approx(expected[c], rel=1e-8, abs=1e-12), c
    assert abs(d["Cl_p"] * p * hb) > 1e-6  # the damping terms are really exercised
    try:
        fdm[jm.SWITCH_DAMPING_PROP] = 0.0
        fdm[jm.SWITCH_SIDE_FORCE_PROP] = 0.0
        set_state(fdm, mach, alpha, beta, rates=rates)
        got = jsbsim_coefficients(fdm)
        assert got["CY"] == 0.0
        for c in ("CX", "CZ", "Cl", "Cm", "Cn"):
            assert got[c] == pytest.approx(fdm[jm.COEFFICIENT_PROPS[c]], rel=1e-12, abs=1e-15), c
    finally:
        fdm[jm.SWITCH_DAMPING_PROP] = 1.0
        fdm[jm.SWITCH_SIDE_FORCE_PROP] = 1.0


def test_mass_inertia_and_cg(root, vehicle):
    mp = vehicle.mass_properties()
    slug_ft2 = SLUG_KG * FT**2
    ixz_textbook = -mp.inertia[0, 2]  # +int x z dm
    for name, ixz in ((vehicle.name, ixz_textbook), (jm.paper_name(vehicle.name), 0.0)):
        f = jm.load_aircraft(root, name)
        set_state(f, 10.0, 0.0, 0.0)
        assert f["inertia/weight-lbs"] == pytest.approx(mp.mass / 0.45359237, rel=1e-12)
        assert f["inertia/mass-slugs"] == pytest.approx(mp.mass / SLUG_KG, rel=1e-7)
        assert f["inertia/ixx-slugs_ft2"] == pytest.approx(mp.inertia[0, 0] / slug_ft2, rel=1e-12)
        assert f["inertia/iyy-slugs_ft2"] == pytest.approx(mp.inertia[1, 1] / slug_ft2, rel=1e-12)
        assert f["inertia/izz-slugs_ft2"] == pytest.approx(mp.inertia[2, 2] / slug_ft2, rel=1e-12)
        # JSBSim reports its tensor entry, minus the textbook product (measured).
        assert f["inertia/ixz-slugs_ft2"] == pytest.approx(-ixz / slug_ft2, rel=1e-12, abs=1e-15)
        # CG in the structural frame (x aft, z up), inches (JSBSim's M->FT factor 3.2808399 is 1.5e-9 off)
        assert f["inertia/cg-x-in"] == pytest.approx(-mp.cg[0] / 0.0254, rel=1e-8)
        assert f["inertia/cg-y-in"] == pytest.approx(mp.cg[1] / 0.0254, abs=1e-9)
        assert f["inertia/cg-z-in"] == pytest.approx(-mp.cg[2] / 0.0254, rel=1e-8)


def test_injected_moments_and_forces_obey_euler_equations(fdm, vehicle):
    """At zero rates: Ixx p' - Ixz r' = L, Izz r' - Ixz p' = N (Etkin & Reid eq. 4.8,1), Ixz = +int xz dm."""
    mp = vehicle.mass_properties()
    ixx, iyy, izz, ixz = mp.inertia[0, 0], mp.inertia[1, 1], mp.inertia[2, 2], -mp.inertia[0, 2]
    det = ixx * izz - ixz**2

    def accelerations():
        return np.array(
            [
                fdm["accelerations/pdot-rad_sec2"],
                fdm["accelerations/qdot-rad_sec2"],
                fdm["accelerations/rdot-rad_sec2"],
                fdm["accelerations/udot-ft_sec2"] * FT,
                fdm["accelerations/vdot-ft_sec2"] * FT,
                fdm["accelerations/wdot-ft_sec2"] * FT,
            ]
        )

    set_state(fdm, 10.0, 0.0, 0.0)
    base = accelerations()
    L, M, N, X, Y, Z = 1500.0, -800.0, 600.0, 2000.0, -900.0, 700.0
    try:
        for prop, val in zip(
            (
                jm.INJECTED_ROLL_MOMENT_PROP,
                jm.INJECTED_PITCH_MOMENT_PROP,
                jm.INJECTED_YAW_MOMENT_PROP,
                jm.INJECTED_FORCE_X_PROP,
                jm.INJECTED_FORCE_Y_PROP,
                jm.INJECTED_FORCE_Z_PROP,
            ),
            (L, M, N, X, Y, Z),
            strict=True,
        ):
            fdm[prop] = val
        assert fdm.run_ic()
        delta = accelerations() - base
    finally:
        set_state(fdm, 10.0, 0.0, 0.0)
    expected = np.array(
        [(izz * L + ixz * N) / det, M / iyy, (ixz * L + ixx * N) / det, X / mp.mass, Y / mp.mass, Z / mp.mass]
    )
    np.testing.assert_allclose(delta, expected, rtol=1e-7)
    assert jm.DRAG_CANCEL_FORCE_PROP == jm.INJECTED_FORCE_X_PROP


def test_all_products_of_inertia_of_an_asymmetric_body(tmp_path):
    """J w' = M at zero rates, J the body-axes tensor about the CG (every product's sign and frame)."""
    verts = np.array([[0.0, 0.0, 0.0], [-3.0, -0.5, 0.3], [-3.0, 0.7, 0.2], [-2.5, 0.1, -0.6]])
    body = Vehicle("skew", verts, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    comps = aerodb.build_components(
        body, mach=[8.0, 10.0], alpha_deg=[0.0, 2.0], beta_deg=[-1.0, 0.0, 1.0], deflection_deg=[-1.0, 1.0]
    )
    jm.write_aircraft(body, comps, tmp_path)
    f = jm.load_aircraft(tmp_path, "skew")
    J = body.mass_properties().inertia
    assert abs(J[0, 1]) > 1.0 and abs(J[1, 2]) > 1.0 and abs(J[0, 2]) > 1.0

    def rates_dot(moment):
        for prop, val in zip(jm.INJECTED_MOMENT_PROPS.values(), moment, strict=True):
            f[prop] = val
        set_state_keep(f)
        return np.array([f[f"accelerations/{x}dot-rad_sec2"] for x in "pqr"])

    base = rates_dot((0.0, 0.0, 0.0))
    for moment in ((1000.0, 0.0, 0.0), (0.0, 1000.0, 0.0), (0.0, 0.0, 1000.0)):
        np.testing.assert_allclose(rates_dot(moment) - base, np.linalg.solve(J, moment), rtol=1e-7, atol=1e-9)


def set_state_keep(fdm):
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/h-sl-ft"] = 20000.0 / FT
    fdm["ic/mach"] = 9.0
    fdm["ic/alpha-deg"] = 1.0
    fdm["ic/beta-deg"] = 0.0
    assert fdm.run_ic()


def test_channel_mixing_limits_and_sas_laws(low_fins_fdm, low_fins):
    fdm, vehicle = low_fins_fdm, low_fins
    sas = vehicle.sas
    set_state(fdm, 10.0, 0.0, 0.0, channels={"elevator": 4.0, "aileron": 3.0, "rudder": 40.0})
    for s in vehicle.control_surfaces:
        raw = sum(g * {"elevator": 4.0, "aileron": 3.0, "rudder": 40.0}[c] for c, g in s.channels.items())
        lo, hi = s.deflection_limits_deg
        assert fdm[jm.surface_position_prop(s.name)] == pytest.approx(min(max(raw, lo), hi), abs=1e-12), s.name
    assert fdm[jm.CHANNEL_POS_PROPS["rudder"]] == pytest.approx(25.0)  # clipped to the fins' limit
    # SAS laws, as documented in the vehicle file
    fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] = 0.5
    try:
        set_state(fdm, 10.0, 0.0, 0.3, rates=(0.02, 0.0, 0.01), phi_deg=3.0, sas=True)

        def expected():
            p_deg, r_deg = math.degrees(fdm["velocities/p-rad_sec"]), math.degrees(fdm["velocities/r-rad_sec"])
            qbar_pa = fdm["aero/qbar-psf"] * 4.4482216152605 / 0.3048**2
            sched = min(sas["gain_schedule_qbar_ref_Pa"] / qbar_pa, sas["gain_schedule_max_factor"])
            kphi, kp = sas["roll_hold_kphi_deg_per_deg"], sas["roll_hold_kp_deg_per_deg_s"]
            ail = sched * (kphi * (sas["roll_hold_phi_command_deg"] - fdm["attitude/phi-deg"]) - kp * p_deg)
            rud = (
                sched * fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] * r_deg
                - sched * sas["sideslip_feedback_kbeta_deg_per_deg"] * fdm["aero/beta-deg"]
                + sas["aileron_rudder_interconnect_k_deg_per_deg"] * ail
            )
            return sched, ail, rud

        sched, ail, rud = expected()
        assert 0.9 < sched < 1.1 and fdm[jm.SAS_SCHEDULE_FACTOR_PROP] == pytest.approx(sched, rel=1e-12)
        assert fdm[jm.CHANNEL_POS_PROPS["aileron"]] == pytest.approx(ail, rel=1e-12)
        assert fdm[jm.CHANNEL_POS_PROPS["rudder"]] == pytest.approx(rud, rel=1e-12)
        fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] = 2.0  # writable at run time: the next step's FCS uses it
        fdm[jm.SAS_PROPS["sideslip_feedback_enabled"]] = 0.0
        fdm.run()  # JSBSim propagates the state first, then runs the FCS on the new state
        rud = (
            fdm[jm.SAS_SCHEDULE_FACTOR_PROP] * 2.0 * math.degrees(fdm["velocities/r-rad_sec"])
            + sas["aileron_rudder_interconnect_k_deg_per_deg"] * fdm[jm.CHANNEL_SAS_PROPS["aileron"]]
        )
        assert fdm[jm.CHANNEL_POS_PROPS["rudder"]] == pytest.approx(rud, rel=1e-12)
        # the schedule: at 50 km the gains are qbar_ref / qbar (about 69) times larger
        set_state(fdm, 10.0, 0.0, 0.0, altitude_m=50000.0, sas=True)
        qbar_pa = fdm["aero/qbar-psf"] * 4.4482216152605 / 0.3048**2
        assert fdm[jm.SAS_SCHEDULE_FACTOR_PROP] == pytest.approx(sas["gain_schedule_qbar_ref_Pa"] / qbar_pa, rel=1e-12)
        assert 60.0 < fdm[jm.SAS_SCHEDULE_FACTOR_PROP] < 80.0
    finally:
        fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] = sas["yaw_damper_kr_deg_per_deg_s"]


def test_sas_signs_oppose_the_motion(low_fins_fdm, low_fins):
    """The roll hold's aileron rolls the vehicle back; the yaw damper's rudder opposes r (database signs)."""
    fdm, vehicle = low_fins_fdm, low_fins
    set_state(fdm, 10.0, 0.0, 0.0, phi_deg=0.5, sas=True)  # aileron -2.5 deg: the linear range
    assert fdm[jm.COEFFICIENT_PROPS["Cl"]] < 0.0  # phi > 0 (right wing down) -> rolling moment to the left
    fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] = 1.0
    try:
        set_state(fdm, 10.0, 0.0, 0.0, rates=(0.0, 0.0, 0.05), sas=True)
        fdm[jm.SAS_ROLL_HOLD_ON_PROP] = 0.0
        assert fdm.run_ic()
        assert fdm[jm.COEFFICIENT_PROPS["Cn"]] < 0.0  # r > 0 -> yawing moment to the left
        # sideslip feedback alone: beta > 0 (wind from the right) -> rudder < 0 -> more nose-right Cn
        cn_off = None
        for on in (0.0, 1.0):
            set_state(fdm, 10.0, 0.0, 0.5)
            fdm[jm.SAS_PROPS["sideslip_feedback_enabled"]] = on
            assert fdm.run_ic()
            if on:
                assert fdm[jm.CHANNEL_POS_PROPS["rudder"]] < 0.0
                assert fdm[jm.COEFFICIENT_PROPS["Cn"]] > cn_off
            else:
                cn_off = fdm[jm.COEFFICIENT_PROPS["Cn"]]
        # aileron-rudder interconnect: an aileron command yaws (almost) nothing with it, clearly without it
        cn = {}
        for on in (0.0, 1.0):
            set_state(fdm, 10.0, 0.0, 0.0, channels={"aileron": 2.0})
            fdm[jm.SAS_PROPS["aileron_rudder_interconnect_enabled"]] = on
            assert fdm.run_ic()
            set_state_cn = fdm[jm.COEFFICIENT_PROPS["Cn"]]
            set_state(fdm, 10.0, 0.0, 0.0)
            cn[on] = set_state_cn - fdm[jm.COEFFICIENT_PROPS["Cn"]]
        assert abs(cn[1.0]) < 0.1 * abs(cn[0.0])
    finally:
        fdm[jm.SAS_YAW_DAMPER_GAIN_PROP] = vehicle.sas["yaw_damper_kr_deg_per_deg_s"]


def test_lqr_law_is_the_schedules(fdm, vehicle):
    """JSBSim reading the scheduled law we wrote: at states off every breakpoint, the aircraft's
    aileron and rudder SAS equal -K x with K = scheduled_gains (bilinear in Mach and log10 qbar,
    the hsv_jsbsim.stability.schedule evaluation), and the pitch SAS G (alpha - cmd) + G_q q."""
    from hsv_jsbsim.stability.schedule import schedule_for, scheduled_gains

    sch = schedule_for(vehicle)
    for mach, alt, beta, rates, phi in (
        (10.0, 20000.0, 0.3, (0.02, 0.003, 0.01), 3.0),
        (7.3, 43000.0, -0.7, (-0.01, 0.0, 0.02), -1.5),
        (21.7, 31000.0, 0.2, (0.0, -0.002, -0.01), 0.4),
    ):
        set_state(fdm, mach, 2.0, beta, altitude_m=alt, rates=rates, phi_deg=phi, lqr=True)
        fdm[jm.PITCH_SAS_PROPS["enabled"]] = 1.0
        fdm[jm.PITCH_SAS_PROPS["alpha_command_deg"]] = 1.0
        for k in ("kalpha_deg_per_deg", "kq_deg_per_deg_s"):
            fdm[jm.PITCH_SAS_PROPS[k]] = 0.0
        assert fdm.run_ic()
        qbar = fdm["aero/qbar-psf"] * 4.4482216152605 / 0.3048**2
        g = scheduled_gains(sch, fdm["velocities/mach"], qbar)
        x = np.array(
            [
                math.degrees(fdm[jm.SAS_BETA_PROP]),
                math.degrees(fdm["velocities/p-rad_sec"]),
                math.degrees(fdm["velocities/r-rad_sec"]),
                fdm["attitude/phi-deg"] - vehicle.sas.get("roll_hold_phi_command_deg", 0.0),
            ]
        )
        u = -g["lateral"] @ x
        assert fdm[jm.CHANNEL_SAS_PROPS["aileron"]] == pytest.approx(u[0], rel=1e-9, abs=1e-12), (mach, alt)
        assert fdm[jm.CHANNEL_SAS_PROPS["rudder"]] == pytest.approx(u[1], rel=1e-9, abs=1e-12), (mach, alt)
        e = g["pitch_alpha"] * (fdm["aero/alpha-deg"] - 1.0) + g["pitch_q"] * math.degrees(fdm["velocities/q-rad_sec"])
        assert fdm[jm.CHANNEL_SAS_PROPS["elevator"]] == pytest.approx(float(e), rel=1e-9, abs=1e-12), (mach, alt)
    fdm[jm.PITCH_SAS_PROPS["enabled"]] = 0.0


def test_bad_input(tmp_path, vehicle, components):
    with pytest.raises(InputError, match="does not exist"):
        jm.load_aircraft(tmp_path, "no_such_aircraft")
    with pytest.raises(InputError, match="not a directory"):
        jm.load_aircraft(tmp_path / "missing_root", "x")
    bad = tmp_path / "aircraft" / "broken"
    bad.mkdir(parents=True)
    (bad / "broken.xml").write_text('<?xml version="1.0"?>\n<fdm_config name="broken" version="2.0"></fdm_config>\n')
    with pytest.raises(InputError, match="load_model returned False"):
        jm.load_aircraft(tmp_path, "broken")
    with pytest.raises(InputError, match="body_Cn"):
        jm.aircraft_xml(vehicle, components.drop_vars("body_Cn"))
    nan = components.copy(deep=True)
    nan["Cl_p"][0, 0, 0] = np.nan
    with pytest.raises(InputError, match="Cl_p"):
        jm.write_aircraft(vehicle, nan, tmp_path / "out")
    assert not (tmp_path / "out").exists()  # nothing half-written
    with pytest.raises(InputError, match="surfaces"):
        jm.aircraft_xml(vehicle, components.isel(surface=[0, 1]))
    moved = components.copy()
    moved.attrs["cg_m"] = [0.0, 0.0, 0.0]
    with pytest.raises(InputError, match="cg_m"):
        jm.aircraft_xml(vehicle, moved)


@pytest.mark.slow
def test_cli_writes_loadable_aircraft(tmp_path, monkeypatch, vehicle):
    # The CLI's own default grid is what the committed-aircraft test covers; here a small one
    # (wide enough in deflection for the scripts' pitch trims).
    components = aerodb.build_components(
        vehicle,
        mach=[8.0, 10.0, 12.0],
        alpha_deg=[-2.5, 0.0, 2.5, 5.0, 7.5],
        beta_deg=[-2.0, 0.0, 2.0],
        deflection_deg=[-25.0, -10.0, 0.0, 10.0, 25.0],
    )
    monkeypatch.setattr(jm, "build_default_components", lambda v, grid=None: components)
    assert hsv_main(["build-aircraft", "--root", str(tmp_path)]) == 0
    for name in (vehicle.name, jm.paper_name(vehicle.name)):
        jm.load_aircraft(tmp_path, name)
    assert sorted(p.name for p in (tmp_path / "scripts").iterdir()) == sorted(jm.script_texts(vehicle, components))
    assert hsv_main(["build-aircraft", "--root", str(tmp_path / "f.txt"), "--vehicle", "no_such_vehicle"]) == 2


# numbers as the writer prints them: shortest repr, and in tables compact (.5, -.25, 10, 1e-5)
_NUMBER = re.compile(r"-?(?:\d+\.\d*|\.\d+|\d+)(?:e[-+]?\d+)?")


def _same_text_and_numbers(a: str, b: str) -> bool:
    """Equal text, numbers equal to 1e-12 relative or 1e-10 absolute.

    The absolute part is for coefficients near zero: they are sums of O(1) facet terms, so a
    different numpy/scipy build changes them in the last bits of the terms, not of the sum
    (seen: 4e-12 absolute, 3e-11 relative on a -0.006 coefficient, numpy 2.4 against the
    build that wrote the committed files).  A stale aircraft differs by far more."""
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    x = np.array(_NUMBER.findall(a), dtype=float)
    y = np.array(_NUMBER.findall(b), dtype=float)
    return x.shape == y.shape and bool(np.allclose(x, y, rtol=1e-12, atol=1e-10))


def test_script_events_ramps_delays_and_functions():
    """The script writer's <event>: steps, FG_RAMP sets, function-valued sets and <delay>; bad
    ramps and delays are InputErrors."""
    text = jm._event(
        "e",
        "simulation/sim-time-sec ge 1.0",
        {"a/b": 2.0, "c/d": jm.Ramp(30.0, 2.5), "e/f": jm.Function("<value>3.0</value>")},
        delay_s=1.5,
    )
    assert text.splitlines() == [
        '    <event name="e">',
        "      <condition>simulation/sim-time-sec ge 1.0</condition>",
        "      <delay>1.5</delay>",
        '      <set name="a/b" value="2.0"/>',
        '      <set name="c/d" value="30.0" action="FG_RAMP" tc="2.5"/>',
        '      <set name="e/f">',
        "        <function><value>3.0</value></function>",
        "      </set>",
        "    </event>",
    ]
    with pytest.raises(InputError, match="tc_s"):
        jm._event("e", "x ge 1", {"a": jm.Ramp(1.0, 0.0)})
    with pytest.raises(InputError, match="delay"):
        jm._event("e", "x ge 1", {"a": 1.0}, delay_s=-1.0)


def test_kick_events_and_baseline_names():
    """Kicks at given times (on at t, off at t + length) or after a trigger (<delay>), optionally
    scaled by 1/sqrt(qbar); the baseline of X_kicks.xml is X.xml."""
    ev = jm.kick_events([3.0, 11.0], rudder_deg=1.5, length_s=0.2)
    assert len(ev) == 4
    assert "sim-time-sec ge 3.0<" in ev[0] and 'value="1.5"' in ev[0]
    assert "sim-time-sec ge 3.2<" in ev[1] and 'value="0.0"' in ev[1]
    assert "sim-time-sec ge 11.2<" in ev[3]
    ev = jm.kick_events(trigger="position/h-sl-meters le 25000.0", delays_s=[0.1], qbar_ref_Pa=5000.0)
    assert "<delay>0.1</delay>" in ev[0] and "<delay>0.3</delay>" in ev[1]
    assert "<property>aero/qbar-psf</property>" in ev[0]
    assert f"<value>{5000.0 / PSF_PA!r}</value>" in ev[0]
    with pytest.raises(InputError, match="either"):
        jm.kick_events()
    with pytest.raises(InputError, match="length_s"):
        jm.kick_events([1.0], length_s=0.0)
    with pytest.raises(InputError, match="qbar_ref_Pa"):
        jm.kick_events([1.0], qbar_ref_Pa=-1.0)
    assert jm.kick_baseline_name("htv2_like_glide_50km_to_20km_kicks.xml") == "htv2_like_glide_50km_to_20km.xml"
    assert jm.kick_baseline_name("scripts/x_pullup_25km_kicks.xml") == "scripts/x_pullup_25km.xml"
    assert jm.kick_baseline_name("x_pullup_25km.xml") is None
    times = jm.glide_kick_times_s()
    assert times[0] == jm.KICK_FIRST_S and np.allclose(np.diff(times), jm.KICK_INTERVAL_S)
    assert times[-1] <= jm.KICKS_UNTIL_S < times[-1] + jm.KICK_INTERVAL_S


def _run_children(text):
    """The <event> elements of a script's <run>, as XML text, by name."""
    import xml.etree.ElementTree as ET

    run = ET.fromstring(text).find("run")
    return {e.get("name"): ET.tostring(e, encoding="unicode") for e in run.findall("event")}, dict(run.attrib)


def test_each_kicked_script_is_its_baseline_plus_kicks(vehicle, components):
    """Every *_kicks.xml script has a baseline (kick_baseline_name) among the scripts, with the
    same aircraft, initialisation, run and events except the yaw kicks."""
    texts = jm.script_texts(vehicle, components)
    kicked = [n for n in texts if jm.kick_baseline_name(n)]
    assert sorted(kicked) == sorted(
        f"{vehicle.name}_{s}_kicks.xml" for s in ("glide_50km_to_20km", "pullup_25km", "bank_reversal_30km")
    )
    for name in kicked:
        base = jm.kick_baseline_name(name)
        assert base in texts
        ev_k, run_k = _run_children(texts[name])
        ev_b, run_b = _run_children(texts[base])
        assert run_k == run_b
        kicks = {n for n in ev_k if n.startswith("yaw kick")}
        assert len(kicks) >= 4 and len(kicks) % 2 == 0
        assert {n: v for n, v in ev_k.items() if n not in kicks} == ev_b
        assert re.search(r'<use aircraft="[^"]+" initialize="[^"]+"/>', texts[name]).group(0) in texts[base]


@pytest.mark.slow
def test_kicked_glide_flies_its_baseline_until_the_first_kick(repo_root, vehicle):
    """In plain JSBSim the kicked glide and the glide are the same flight, bit for bit, until the
    first kick (so beta - beta_baseline is the kicks' response), and differ after it."""

    def run(script, t_end):
        f = jsbsim.FGFDMExec(str(repo_root))
        f.set_debug_level(0)
        assert f.load_script(f"scripts/{vehicle.name}_{script}.xml")
        assert f.run_ic()
        rows = []
        while f["simulation/sim-time-sec"] < t_end and f.run():
            rows.append((f["simulation/sim-time-sec"], f["aero/beta-deg"], f["fcs/rudder-cmd-deg"]))
        return np.array(rows)

    t_end = jm.KICK_FIRST_S + 1.0
    k = run("glide_50km_to_20km_kicks", t_end)
    b = run("glide_50km_to_20km", t_end)
    assert k.shape == b.shape
    before = k[:, 0] <= jm.KICK_FIRST_S + 1e-9
    np.testing.assert_array_equal(k[before, 1], b[before, 1])
    assert np.all(b[:, 2] == 0.0) and k[:, 2].max() > 0.5
    assert np.abs(k[~before, 1] - b[~before, 1]).max() > 1e-3


@pytest.mark.slow
def test_committed_aircraft_and_scripts_are_current(repo_root, vehicle):
    """aircraft/ and scripts/ in the repository are what the writer produces now (`hsv build-aircraft`)."""
    files = jm.build_aircraft_files(vehicle)
    assert len(files) == 16
    for rel, text in files.items():
        path = repo_root / rel
        assert path.is_file(), f"{rel} is missing: run `hsv build-aircraft`"
        assert _same_text_and_numbers(path.read_text(), text), f"{rel} is stale: run `hsv build-aircraft`"
        assert path.stat().st_size < 8e6
    # and the writer is deterministic: the same inputs give the same bytes
    assert jm.build_aircraft_files(vehicle) == files


SCRIPTS = (
    "20km_mach10_yaw_kick",
    "50km_mach10_yaw_kick",
    "glide_50km_to_20km",
    "glide_50km_to_20km_kicks",
    "pullup_25km",
    "pullup_25km_kicks",
    "bank_reversal_30km",
    "bank_reversal_30km_kicks",
)


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS)
def test_committed_scripts_run_in_plain_jsbsim(repo_root, vehicle, script):
    """Each example script runs in JSBSim alone (no Python hook), its SAS keeps the vehicle
    upright and the manoeuvres fly as commanded."""
    f = jsbsim.FGFDMExec(str(repo_root))
    f.set_debug_level(0)
    assert f.load_script(f"scripts/{vehicle.name}_{script}.xml")
    assert f.run_ic()
    h0 = f["position/h-sl-meters"]
    beta_max = phi_max = phi_min = alpha_max = gamma_max = 0.0
    cmd_jump = 0.0  # the largest change of the bank or alpha command in one step [deg]
    last = (0.0, 0.0)
    phi_cmd = jm.SAS_PROPS["roll_hold_phi_command_deg"]
    alpha_cmd = jm.PITCH_SAS_PROPS["alpha_command_deg"]
    t_pass = None
    while f.run():
        beta_max = max(beta_max, abs(f["aero/beta-deg"]))
        phi_max = max(phi_max, f["attitude/phi-deg"])
        phi_min = min(phi_min, f["attitude/phi-deg"])
        h = f["position/h-sl-meters"]
        if h < 29000.0 and f["simulation/sim-time-sec"] > 0.01:  # after the start, away from the 30 km alpha step
            alpha_max = max(alpha_max, f["aero/alpha-deg"])
            gamma_max = max(gamma_max, f["flight-path/gamma-deg"])
            cmd_jump = max(cmd_jump, abs(f[phi_cmd] - last[0]), abs(f[alpha_cmd] - last[1]))
        if t_pass is None and h <= 30000.0:
            t_pass = f["simulation/sim-time-sec"]
        last = (f[phi_cmd], f[alpha_cmd])
    t = f["simulation/sim-time-sec"]
    assert math.isfinite(f["aero/beta-deg"]) and math.isfinite(f["position/h-sl-meters"])
    assert f["simulation/integrator/rate/rotational"] == 3  # Adams-Bashforth 2
    # the default vehicle flies the scheduled LQR lateral law and the scheduled pitch gains
    assert f[jm.SAS_PROPS["lqr_schedule_enabled"]] == 1.0 and f[jm.SAS_PROPS["pitch_schedule_enabled"]] == 1.0
    assert f[jm.SAS_ROLL_HOLD_ON_PROP] == 0.0 and f[jm.PITCH_SAS_PROPS["enabled"]] == 1.0
    assert beta_max < 5.0  # no divergence
    # the commands ramp (FG_RAMP: at most 20 deg/s of bank, 3 deg/s of alpha, at 1 ms)
    assert cmd_jump < 0.021
    if script.startswith("bank_reversal"):
        assert phi_max == pytest.approx(jm.BANK_DEG, abs=1.0) and phi_min == pytest.approx(-jm.BANK_DEG, abs=1.0)
        assert f[phi_cmd] == -jm.BANK_DEG
        # ends BANK_END_S after passing 30 km, or at 20 km first
        assert t == pytest.approx(t_pass + jm.BANK_END_S, abs=0.01) or f["position/h-sl-meters"] <= 20000.0
    else:
        assert max(phi_max, -phi_min) < 10.0  # no roll-over
    if script.startswith("pullup"):
        assert alpha_max == pytest.approx(jm.PULLUP_ALPHA_DEG, abs=0.2) and gamma_max > 0.5  # pulled up
        assert f[alpha_cmd] == jm.GLIDE_LOW_ALPHA_DEG and f["position/h-sl-meters"] < jm.PULLUP_ALTITUDE_M + 2000.0
    if script.startswith("glide"):
        assert h0 == pytest.approx(50000.0, abs=1.0)
        assert f["position/h-sl-meters"] <= 20000.0 and t < 600.0  # reached 20 km
        assert 5.0 <= f["velocities/mach"] <= 25.0  # inside the tables
    elif "mach10" in script:
        assert t == pytest.approx(20.0, abs=0.01)  # ran to the end: no divergence stop
        assert beta_max > 1e-3  # the rudder kick excited the lateral motion
    if script.endswith("_kicks"):
        assert beta_max > 0.05  # the kicks excited the lateral motion
