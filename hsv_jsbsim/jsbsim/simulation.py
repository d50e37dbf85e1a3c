"""JSBSim runs of a vehicle with injected pressure-fluctuation moments.

:func:`simulate` flies the JSBSim aircraft of :mod:`hsv_jsbsim.jsbsim.aircraft` from a trimmed
straight-and-level condition with an initial sideslip and injects, every time step, the
fluctuation moments of :mod:`hsv_jsbsim.prms.signals` through the aircraft's external reactions;
:func:`run_script` does the same for a JSBSim script.  Both return a :class:`pandas.DataFrame`
time history (:data:`COLUMNS`) whose ``attrs`` hold the run's metadata, drift and growth rate.

How a run is set up (each step measured on this machine, see ``../shared/DESIGN.md``):

* **Integrators**: ``simulation/integrator/rate/rotational`` and ``position/rotational`` are set
  to Adams-Bashforth 2 (JSBSim's enum ``eIntegrateType``: 0 none, 1 rectangular Euler,
  2 trapezoidal, 3 AB2, 4 AB3, 5 AB4; FGPropagate.h).  JSBSim's default explicit Euler adds
  dt/(2 ln 10) log10/s of spurious growth; AB2's error on an undamped mode of angular frequency
  w is a growth of (w dt)^4 / (4 dt) 1/s (1e-6 1/s at 8 rad/s and dt = 1 ms) and it stays stable
  for real roots down to -1/dt (AB3 only to -0.55/dt), hence AB2.
* **Initial conditions** in JSBSim's required order: position (latitude 0, longitude 0, the
  altitude), then Mach, then alpha and beta, then heading (east, psi = 90 deg) and flight-path
  angle 0, wings level.  The initial pitch rate is the rate -V/r at which the local horizontal
  turns (r = distance to the Earth's centre), so a trimmed vehicle follows the curved
  constant-altitude path instead of flying a tangent line out of it.
* **Trim** (``assumptions="full"``): Newton iteration on (alpha, elevator command) that zeroes
  JSBSim's body-axis accelerations wdot and qdot at beta = 0: lift balances weight minus the
  centrifugal term at the initial altitude, the pitching moment is zero.  ``alpha_deg`` is the
  starting guess; the trimmed alpha is reported (``attrs["alpha_trim_deg"]``).  Mach is not held
  (drag decelerates the glider) unless ``hold_mach=True`` adds a constant forward force equal to
  the trim drag.  The altitude, Mach and alpha drift over the run are reported.
* **The paper's assumptions** (``assumptions="paper"``, Wei & Huang's simplifications (1)-(4)):
  the Ixz = 0 variant of the aircraft (:func:`hsv_jsbsim.jsbsim.aircraft.paper_name`); damping
  derivatives and side force switched off (``SWITCH_DAMPING_PROP``, ``SWITCH_SIDE_FORCE_PROP``);
  the SAS off; and, every step, external reactions that remove what the paper's Eq. (4) drops:

  - the force: ``F_ext = T_lb G - F_aero`` cancels the aerodynamic force (drag and lift) and
    replaces it, with gravity, by the constant local-frame force ``G`` found at trim, so the
    centre of mass follows the trimmed constant-altitude, constant-speed path whatever the
    attitude (drag cancelled, Mach and altitude held; no gravity term g/V sin(phi) cos(theta)
    in beta'; the flight condition, hence a and b, stays constant);
  - the pitching moment is cancelled, so alpha stays at ``alpha_deg`` exactly (no trim by
    alpha: the vertical force balance is carried by ``F_ext``), with the elevator at 0 so the
    aerodynamics are those of ``fluctuation.mathieu_coefficients`` (zero deflections);
  - the rotational dynamics relative to the path frame (which turns at the constant rate
    ``w_path`` of the trimmed flight) are made exactly ``J w_rel' = M_aero + M_inj``:
    ``M_ext = w x (J w) - J (w_rel x w_path)`` with w the inertial body rate.  This drops the
    gyroscopic products of rates (the paper's linearisation) including those with the path's
    turn rate, which would otherwise act as a damping of 0.005 log10/s on this vehicle (its
    small Ix and large Cl_beta make p about 50 times r).

  - alpha held: the pitching moment also carries a stiff angle-of-attack hold
    (:data:`ALPHA_HOLD_OMEGA_RAD_S`), since rolling with sideslip turns the velocity into the
    body z axis;
  - roll (``paper_roll``): at alpha_0 = 0 the whole roll moment is cancelled (p = phi = 0, the
    paper's phi ~ 0), so JSBSim integrates beta' = -r, r' = (N_beta beta + N_inj)/Iz: exactly
    the Mathieu equation with a and b of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients`;
    at alpha_0 != 0 the roll is free (p' = (L_beta beta + L_inj)/Ix) so that the kinematic
    beta' = p sin(alpha) - r cos(alpha) carries the paper's -alpha_0 L_beta/Ix term.

  Measured on this vehicle (20 km, Mach 10, 1 Hz): k = 0 within 1e-6 log10/s at scale 0 and
  the Mathieu k within 0.3 % inside the tongue.
* **The step loop** uses cached property nodes with pre-bound ``get_double_value`` /
  ``set_double_value`` methods and the precomputed modulation ``g[n]``
  (:func:`hsv_jsbsim.prms.signals.synthesise`) as a Python list; nothing is allocated per step but
  Python floats.  Every property the loop reads or writes is checked to exist before the run
  (JSBSim silently creates a property on write).  A moment written before ``fdm.run()`` acts over
  that step, computed from the state at its start (one step late, a k change below 3e-5).
* **Fluctuation coefficients**: N_betaf, L_betaf [N m/rad] of ``mathieu_coefficients`` at the
  current Mach and altitude (and the trim alpha), re-evaluated every ``update_interval_s``
  (default 1 s) of simulated time from a 3 x 3 (Mach, altitude) grid around the current
  condition, bilinearly interpolated (the grid is rebuilt when the vehicle leaves it).  With
  ``assumptions="paper"`` they stay at the initial condition (the paper's constant b).
* **Divergence**: the run stops cleanly when |beta| exceeds ``beta_limit_deg`` (every step),
  alpha departs from its initial value by more than ``alpha_limit_deg`` (every recorded row) or
  a recorded state turns non-finite; ``attrs["diverged"]`` and ``attrs["diverged_time_s"]`` say
  so, and the last row is the state that crossed the limit.

Units: SI and the column names' units; JSBSim's English units are converted with the exact
factors of :mod:`hsv_jsbsim.jsbsim.aircraft`.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms.signals import FluctuationSpec, synthesise

__all__ = [
    "ASSUMPTIONS",
    "COLUMNS",
    "AircraftRef",
    "aircraft_envelope",
    "auto_growth_window",
    "broadband_tau_s",
    "default_record_every",
    "load_history",
    "resolve_aircraft",
    "run_script",
    "save_history",
    "simulate",
]

ASSUMPTIONS = ("full", "paper")
#: Columns of every time history, in order.
COLUMNS = (
    "time_s", "beta_deg", "alpha_deg", "p_rad_s", "q_rad_s", "r_rad_s", "phi_deg", "theta_deg",
    "psi_deg", "altitude_m", "mach", "qbar_Pa", "L_injected_Nm", "N_injected_Nm",
)
DEFAULT_BETA_LIMIT_DEG = 30.0
#: A run also stops (diverged) when alpha departs from its initial value by more than this [deg]
#: (checked at every recorded row): the vehicle has lost its trim (tumbling).
DEFAULT_ALPHA_LIMIT_DEG = 30.0
#: The paper mode's angle-of-attack hold: a pitch moment -Iyy (w^2 (alpha - alpha0) + 2 zeta w
#: alphadot), w = min(this, 0.3/dt) [rad/s].  Rolling with sideslip turns the velocity into the
#: body z axis (alpha' = q - p tan(beta) ...); the hold pitches the body to keep alpha constant.
ALPHA_HOLD_OMEGA_RAD_S = 2.0 * math.pi * 40.0
ALPHA_HOLD_ZETA = 0.8
#: The full mode's pitch stability augmentation (elevator = trim + k_alpha (alpha - alpha_trim)
#: + k_q (q - q_trim)), placing the short period at this frequency and damping.  The default
#: vehicle is statically unstable in pitch (Cm_alpha = +0.04/rad at Mach 10: the CG of a
#: uniform tetrahedron lies aft of the neutral point; e-folding time about 0.07 s at 20 km).
PITCH_SAS_OMEGA_RAD_S = 2.0 * math.pi * 3.0
PITCH_SAS_ZETA = 0.7
#: JSBSim's enum value of Adams-Bashforth 2 (eIntegrateType: 3 = AB2, 4 = AB3, 5 = AB4), used for
#: the rotational integrators (DESIGN.md: the Adams-Bashforth family removes Euler's growth).
ADAMS_BASHFORTH_2 = 3
INTEGRATOR_PROPS = ("simulation/integrator/rate/rotational", "simulation/integrator/position/rotational")

_FT_M = 0.3048
_LBF_N = 0.45359237 * 9.80665
_LBFFT_NM = _LBF_N * _FT_M
_SLUG_KG = _LBF_N / _FT_M
_SLUGFT2_KGM2 = _SLUG_KG * _FT_M**2
_PSF_PA = _LBF_N / _FT_M**2
_R2D = 180.0 / math.pi

#: JSBSim state properties that the loop records (column -> (property, factor to the column unit)).
_RECORD = (
    ("beta_deg", "aero/beta-rad", _R2D),
    ("alpha_deg", "aero/alpha-rad", _R2D),
    ("p_rad_s", "velocities/p-rad_sec", 1.0),
    ("q_rad_s", "velocities/q-rad_sec", 1.0),
    ("r_rad_s", "velocities/r-rad_sec", 1.0),
    ("phi_deg", "attitude/phi-rad", _R2D),
    ("theta_deg", "attitude/theta-rad", _R2D),
    ("psi_deg", "attitude/psi-rad", _R2D),
    ("altitude_m", "position/h-sl-ft", _FT_M),
    ("mach", "velocities/mach", 1.0),
    ("qbar_Pa", "aero/qbar-psf", _PSF_PA),
)
_PAPER_READ = (
    "velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec",
    "forces/fbx-aero-lbs", "forces/fby-aero-lbs", "forces/fbz-aero-lbs", "moments/m-aero-lbsft",
    "aero/alphadot-rad_sec", "moments/l-aero-lbsft",
)
_TRIM_READ = (
    "accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2",
    "velocities/vt-fps", "position/radius-to-vehicle-ft", "inertia/mass-slugs",
    "inertia/ixx-slugs_ft2", "inertia/iyy-slugs_ft2", "inertia/izz-slugs_ft2", "inertia/ixz-slugs_ft2",
)

_REPO_ROOT = Path(__file__).resolve().parents[2]


def _jm():
    from hsv_jsbsim.jsbsim import aircraft as jsbsim_model

    return jsbsim_model


# ---------------------------------------------------------------------------------------------
# aircraft resolution
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AircraftRef:
    """A JSBSim aircraft on disk: ``root_dir/aircraft/<name>/<name>.xml``, and its vehicle."""

    root_dir: Path
    name: str
    vehicle: object | None  # hsv_jsbsim.vehicle.geometry.Vehicle, None when unknown

    @property
    def xml_path(self) -> Path:
        return self.root_dir / "aircraft" / self.name / f"{self.name}.xml"


def _cache_root() -> Path:
    import os

    base = os.environ.get("HSV_JSBSIM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "hsv_jsbsim")
    return Path(base) / "aircraft_roots"


def _vehicle_key(vehicle) -> str:
    mp = vehicle.mass_properties()
    h = hashlib.sha1()
    for arr in (vehicle.vertices_m, vehicle.faces, mp.inertia, mp.cg, [mp.mass, vehicle.s_ref_m2, vehicle.b_ref_m, vehicle.c_ref_m]):
        h.update(np.ascontiguousarray(np.asarray(arr, dtype=float)).tobytes())
    h.update(json.dumps(sorted((vehicle.sas or {}).items())).encode())
    for s in vehicle.control_surfaces:
        h.update(repr((s.name, sorted(s.channels.items()), tuple(s.deflection_limits_deg))).encode())
        h.update(np.ascontiguousarray(s.vertices_m, dtype=float).tobytes())
    return h.hexdigest()[:16]


_IXZ_RE = re.compile(r"(<ixz\b[^>]*>)([^<]*)(</ixz>)")


def _paper_variant_from(ref: AircraftRef) -> AircraftRef:
    """The Ixz = 0 variant of an aircraft: the writer's ``<name>_paper`` beside it, or a copy
    of its XML with ``<ixz>`` set to 0 in the cache (nothing else changes)."""
    jm = _jm()
    pname = jm.paper_name(ref.name)
    beside = AircraftRef(ref.root_dir, pname, ref.vehicle)
    if beside.xml_path.is_file():
        return beside
    text = ref.xml_path.read_text()
    if not _IXZ_RE.search(text):
        # no <ixz> element: JSBSim's Ixz is already 0
        return ref
    new = _IXZ_RE.sub(r"\g<1> 0.0 \g<3>", text)
    key = hashlib.sha1(text.encode()).hexdigest()[:16]
    root = _cache_root() / f"paper-{key}"
    folder = root / "aircraft" / pname
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{pname}.xml"
    if not target.is_file() or target.read_text() != new:
        tmp = target.with_suffix(".xml.tmp")
        tmp.write_text(new)
        tmp.replace(target)
    return AircraftRef(root, pname, ref.vehicle)


def resolve_aircraft(vehicle_or_aircraft, assumptions="full", root_dir=None) -> AircraftRef:
    """Find (or write) the JSBSim aircraft for a vehicle, a vehicle name or an aircraft path.

    ``vehicle_or_aircraft``: a :class:`~hsv_jsbsim.vehicle.geometry.Vehicle`, a vehicle name such as
    ``"htv2_like"``, a path to ``.../aircraft/<name>/<name>.xml`` or to its folder.  A vehicle
    uses ``root_dir`` if given, else the repository's ``aircraft/`` when it holds this vehicle,
    else a cache folder (``$HSV_JSBSIM_CACHE`` or ``~/.cache/hsv_jsbsim``) where
    :func:`~hsv_jsbsim.jsbsim.aircraft.write_aircraft` writes it once.  ``assumptions="paper"``
    returns the Ixz = 0 variant.
    """
    if assumptions not in ASSUMPTIONS:
        raise InputError(f"unknown assumptions {assumptions!r}; choose one of {ASSUMPTIONS}")
    from hsv_jsbsim.vehicle.geometry import Vehicle, available_vehicles, load_vehicle

    ref = None
    if isinstance(vehicle_or_aircraft, (str, Path)) and (
        str(vehicle_or_aircraft).endswith(".xml") or Path(vehicle_or_aircraft).is_dir()
    ):
        p = Path(vehicle_or_aircraft)
        if p.is_dir():
            p = p / f"{p.name}.xml"
        if not p.is_file():
            raise InputError(f"no JSBSim aircraft file {str(p)!r}")
        if p.parent.name != p.stem or p.parent.parent.name != "aircraft":
            raise InputError(f"aircraft file {str(p)!r} must sit at <root>/aircraft/<name>/<name>.xml")
        name = p.stem
        vehicle = None
        base = name[: -len("_paper")] if name.endswith("_paper") else name
        if base in available_vehicles():
            vehicle = load_vehicle(base)
        ref = AircraftRef(p.parent.parent.parent.resolve(), name, vehicle)
    else:
        if isinstance(vehicle_or_aircraft, Vehicle):
            vehicle = vehicle_or_aircraft
        elif isinstance(vehicle_or_aircraft, (str, Path)):
            vehicle = load_vehicle(vehicle_or_aircraft)
        else:
            raise InputError(f"vehicle_or_aircraft must be a Vehicle, a vehicle name or an aircraft path, "
                             f"got {type(vehicle_or_aircraft).__name__}")
        if root_dir is not None:
            ref = AircraftRef(Path(root_dir).resolve(), vehicle.name, vehicle)
        else:
            repo = AircraftRef(_REPO_ROOT, vehicle.name, vehicle)
            same = False
            if repo.xml_path.is_file() and vehicle.name in available_vehicles():
                same = _vehicle_key(load_vehicle(vehicle.name)) == _vehicle_key(vehicle)
            ref = repo if same else AircraftRef(_cache_root() / _vehicle_key(vehicle), vehicle.name, vehicle)
        if not ref.xml_path.is_file():
            _jm().write_aircraft(vehicle, None, ref.root_dir)
    if assumptions == "paper":
        ref = _paper_variant_from(ref)
    return ref


_ENVELOPE_RE = re.compile(r'<function name="hsv/aero/CX-body">(.*?)</function>', re.S)


def aircraft_envelope(xml_path) -> dict | None:
    """(min, max) of the Mach, alpha [deg] and beta [deg] breakpoints of the aircraft's tables
    (keys ``mach``, ``alpha_deg``, ``beta_deg``) and the breakpoints themselves
    (``*_breakpoints*``), read from its body CX table; None for an aircraft not written by
    jsbsim_model."""
    text = Path(xml_path).read_text()
    m = _ENVELOPE_RE.search(text)
    if not m:
        return None
    block = m.group(1)
    betas = [float(x) for x in re.findall(r'<tableData breakPoint="([^"]+)"', block)]
    first = re.search(r"<tableData[^>]*>(.*?)</tableData>", block, re.S).group(1).strip().splitlines()
    alphas = [float(x) for x in first[0].split()]
    machs = [float(line.split()[0]) for line in first[1:] if line.strip()]
    return {"mach": (min(machs), max(machs)), "alpha_deg": (min(alphas), max(alphas)),
            "beta_deg": (min(betas), max(betas)) if betas else (-math.inf, math.inf),
            "mach_breakpoints": tuple(machs), "alpha_breakpoints_deg": tuple(alphas),
            "beta_breakpoints_deg": tuple(betas)}


# ---------------------------------------------------------------------------------------------
# JSBSim helpers
# ---------------------------------------------------------------------------------------------


def _load(ref: AircraftRef):
    return _jm().load_aircraft(ref.root_dir, ref.name)


#: Property-tree branches whose writable values a reused FDM gets back from its as-loaded state.
_RESTORED_BRANCHES = ("ic/", "hsv/", "fcs/", "external_reactions/", "simulation/", "aero/", "ap/",
                      "atmosphere/wind-", "atmosphere/gust-", "atmosphere/turb-", "atmosphere/psiw")


class FDMPool:
    """Loaded JSBSim FDMs kept for reuse by later runs in the same process (one idle FDM per
    aircraft), e.g. inside a Monte Carlo worker: loading an aircraft costs about 0.1 s, a run
    a few tenths.

    ``FGFDMExec`` cannot be pickled, so a pool lives in the process that uses it. Before reuse an
    FDM gets back every writable property under :data:`_RESTORED_BRANCHES` as it was right after
    loading (initial conditions, switches, SAS gains, injected moments, integrator settings), then
    JSBSim's own ``reset_to_initial_conditions``; a test checks that a reused FDM flies a run like a
    fresh one to 1e-9 relative (measured: about 1e-11; the rest of JSBSim's state, e.g. the
    round-off of its initial-condition solution, is not bitwise the same). An FDM whose run
    raised is dropped, not returned.
    """

    def __init__(self):
        self._idle = {}

    @staticmethod
    def _key(ref: AircraftRef):
        return (str(Path(ref.root_dir).resolve()), ref.name)

    @staticmethod
    def _snapshot(fdm):
        names = []
        for line in fdm.query_property_catalog("").splitlines():
            line = line.strip()
            if line.endswith("(RW)") and line.startswith(_RESTORED_BRANCHES):
                names.append(line[: -len("(RW)")].strip())
        return {n: fdm[n] for n in names}

    def acquire(self, ref: AircraftRef):
        """An FDM with ``ref``'s aircraft in its as-loaded state, and its snapshot."""
        entry = self._idle.pop(self._key(ref), None)
        if entry is None:
            fdm = _load(ref)
            return fdm, self._snapshot(fdm)
        fdm, snapshot = entry
        for name, value in snapshot.items():
            fdm[name] = value
        fdm.reset_to_initial_conditions(0)  # the state of the as-loaded initial conditions
        return fdm, snapshot

    def release(self, ref: AircraftRef, fdm, snapshot) -> None:
        """Keep ``fdm`` (after a run that finished) for the next run of the same aircraft."""
        self._idle[self._key(ref)] = (fdm, snapshot)


def _nodes(fdm, paths):
    """Cached property nodes; InputError naming any that does not exist."""
    pm = fdm.get_property_manager()
    missing = [p for p in paths if not pm.hasNode(p)]
    if missing:
        raise InputError(f"JSBSim aircraft {fdm.get_model_name()!r} lacks the properties {missing} "
                         "(JSBSim would silently create them on write)")
    return {p: pm.get_node(p) for p in paths}


def _set_integrators(fdm):
    for p in INTEGRATOR_PROPS:
        fdm[p] = ADAMS_BASHFORTH_2


def _set_ic(fdm, altitude_m, mach, alpha_deg, beta_deg, q_rad_s):
    """Initial conditions in JSBSim's order: position, Mach, alpha/beta, heading/gamma (DESIGN.md)."""
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    fdm["ic/h-sl-ft"] = altitude_m / _FT_M
    fdm["ic/mach"] = mach
    fdm["ic/alpha-deg"] = alpha_deg
    fdm["ic/beta-deg"] = beta_deg
    fdm["ic/psi-true-deg"] = 90.0
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/p-rad_sec"] = 0.0
    fdm["ic/q-rad_sec"] = q_rad_s
    fdm["ic/r-rad_sec"] = 0.0
    if not fdm.run_ic():
        raise InputError(f"JSBSim refused the initial condition altitude {altitude_m} m, Mach {mach}")


def _arc_q(fdm):
    """Pitch rate [rad/s, ECEF-relative] at which the local horizontal turns: -V/r."""
    return -fdm["velocities/vt-fps"] / fdm["position/radius-to-vehicle-ft"]


def _t_l2b(phi, theta, psi):
    """NED -> body rotation matrix of the 3-2-1 Euler angles [rad] (Stevens & Lewis eq. 1.3-20)."""
    sph, cph, sth, cth, sps, cps = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
    return np.array([
        [cth * cps, cth * sps, -sth],
        [sph * sth * cps - cph * sps, sph * sth * sps + cph * cps, sph * cth],
        [cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth],
    ])


def _trim_full(fdm, altitude_m, mach, alpha_deg, hold_mach):
    """Newton trim of (alpha, elevator) zeroing wdot and qdot at beta 0; returns a dict."""
    jm = _jm()
    elev_prop = jm.CHANNEL_CMD_PROPS["elevator"]
    fx_prop = jm.INJECTED_FORCE_PROPS["x"]
    x = np.array([float(alpha_deg), 0.0])
    fdm[fx_prop] = 0.0

    def resid(xv):
        fdm[elev_prop] = xv[1]
        _set_ic(fdm, altitude_m, mach, xv[0], 0.0, 0.0)
        _set_ic(fdm, altitude_m, mach, xv[0], 0.0, _arc_q(fdm))
        return np.array([fdm["accelerations/wdot-ft_sec2"] * _FT_M, fdm["accelerations/qdot-rad_sec2"]])

    f = resid(x)
    ok = False
    for _ in range(12):
        jac = np.empty((2, 2))
        for j, h in enumerate((1e-3, 1e-3)):
            d = np.zeros(2)
            d[j] = h
            jac[:, j] = (resid(x + d) - f) / h
        if abs(np.linalg.det(jac)) < 1e-300 or not np.all(np.isfinite(jac)):
            break
        step = np.linalg.solve(jac, -f)
        step = np.clip(step, -5.0, 5.0)
        x = x + step
        f = resid(x)
        if abs(f[0]) < 1e-7 and abs(f[1]) < 1e-9:
            ok = True
            break
    if not ok:
        raise InputError(f"cannot trim at altitude {altitude_m} m, Mach {mach}: residual wdot "
                         f"{f[0]:.3g} m/s^2, qdot {f[1]:.3g} rad/s^2 at alpha {x[0]:.3g} deg, elevator {x[1]:.3g} deg")
    fx = 0.0
    if hold_mach:
        u0 = fdm["accelerations/udot-ft_sec2"]
        fdm[fx_prop] = 1000.0
        fdm.run_ic()
        u1 = fdm["accelerations/udot-ft_sec2"]
        fx = -u0 / (u1 - u0) * 1000.0
        fdm[fx_prop] = fx
        fdm.run_ic()
    return {"alpha_trim_deg": float(x[0]), "elevator_trim_deg": float(x[1]), "trim_force_x_N": float(fx),
            "trim_residual_wdot_m_s2": float(f[0]), "trim_residual_qdot_rad_s2": float(f[1]),
            "dqdot_dalpha_per_s2_deg": float(jac[1, 0]), "dqdot_delevator_per_s2_deg": float(jac[1, 1])}


def pitch_sas_gains(dqdot_dalpha, dqdot_delevator, omega_rad_s=None, zeta=None):
    """Gains of the pitch stability augmentation that places the short-period roots at
    ``omega_rad_s`` with damping ``zeta``, from the trim's pitch-acceleration derivatives
    [rad/s^2 per deg of alpha and of elevator]:
    k_alpha = -(omega^2 + M_alpha)/M_delta [deg/rad], k_q = -2 zeta omega/M_delta [deg/(rad/s)],
    with M_alpha in rad/s^2 per rad (the lift term Z_alpha/(m V) ~ 0.2 1/s is neglected)."""
    omega = PITCH_SAS_OMEGA_RAD_S if omega_rad_s is None else float(omega_rad_s)
    zeta = PITCH_SAS_ZETA if zeta is None else float(zeta)
    if not (math.isfinite(dqdot_delevator) and abs(dqdot_delevator) > 0.0):
        raise InputError("the elevator has no pitch authority at the trim: no pitch SAS possible")
    m_alpha = dqdot_dalpha * _R2D
    return {"k_alpha_deg_per_rad": -(omega**2 + m_alpha) / dqdot_delevator,
            "k_q_deg_per_rad_s": -2.0 * zeta * omega / dqdot_delevator}


def _trim_paper(fdm, altitude_m, mach, alpha_deg):
    """External force and pitching moment that hold the trimmed path at alpha = alpha_deg.

    Returns (info, G_ned [N], w_path_ned [rad/s]) for the per-step compensation."""
    jm = _jm()
    fx, fy, fz = (jm.INJECTED_FORCE_PROPS[a] for a in "xyz")
    mprop = jm.INJECTED_PITCH_MOMENT_PROP
    fdm[jm.CHANNEL_CMD_PROPS["elevator"]] = 0.0
    for p in (fx, fy, fz, mprop):
        fdm[p] = 0.0
    _set_ic(fdm, altitude_m, mach, alpha_deg, 0.0, 0.0)
    _set_ic(fdm, altitude_m, mach, alpha_deg, 0.0, _arc_q(fdm))
    mass_kg = fdm["inertia/mass-slugs"] * _SLUG_KG
    f_ext = np.array([-fdm["forces/fbx-aero-lbs"], -fdm["forces/fby-aero-lbs"], -fdm["forces/fbz-aero-lbs"]]) * _LBF_N
    m_ext = -fdm["moments/m-aero-lbsft"] * _LBFFT_NM
    for _ in range(4):
        fdm[fx], fdm[fy], fdm[fz], fdm[mprop] = f_ext[0], f_ext[1], f_ext[2], m_ext
        fdm.run_ic()
        acc = np.array([fdm["accelerations/udot-ft_sec2"], fdm["accelerations/vdot-ft_sec2"],
                        fdm["accelerations/wdot-ft_sec2"]]) * _FT_M
        qdot = fdm["accelerations/qdot-rad_sec2"]
        if np.max(np.abs(acc)) < 1e-9 and abs(qdot) < 1e-11:
            break
        f_ext = f_ext - mass_kg * acc
        m_ext = m_ext - fdm["inertia/iyy-slugs_ft2"] * _SLUGFT2_KGM2 * qdot
    f_aero = np.array([fdm["forces/fbx-aero-lbs"], fdm["forces/fby-aero-lbs"], fdm["forces/fbz-aero-lbs"]]) * _LBF_N
    tlb = _t_l2b(fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], fdm["attitude/psi-rad"])
    g_ned = tlb.T @ (f_ext + f_aero)
    w_body = np.array([fdm["velocities/pi-rad_sec"], fdm["velocities/qi-rad_sec"], fdm["velocities/ri-rad_sec"]])
    w_ned = tlb.T @ w_body
    info = {"alpha_trim_deg": float(alpha_deg), "elevator_trim_deg": 0.0,
            "trim_force_x_N": float(f_ext[0]), "trim_force_z_N": float(f_ext[2]),
            "trim_pitch_moment_Nm": float(m_ext),
            "trim_residual_wdot_m_s2": float(acc[2]), "trim_residual_qdot_rad_s2": float(qdot)}
    return info, g_ned, w_ned


# ---------------------------------------------------------------------------------------------
# fluctuation coefficients on the documented schedule
# ---------------------------------------------------------------------------------------------


class _Coefficients:
    """N_betaf, L_betaf [N m/rad] at (Mach, altitude), bilinear on a local 3x3 grid."""

    DM = 0.05   # relative Mach half-width of the local grid
    DH = 2000.0  # altitude half-width [m]

    def __init__(self, vehicle, alpha_deg):
        self.vehicle = vehicle
        self.alpha_deg = alpha_deg
        self.grid = None

    def _build(self, mach, alt):
        from hsv_jsbsim.aero.atmosphere import MAX_ALTITUDE_M
        from hsv_jsbsim.prms.levels import mathieu_coefficients

        ms = mach * np.array([1 - self.DM, 1.0, 1 + self.DM])
        hs = np.clip(alt + np.array([-self.DH, 0.0, self.DH]), 0.0, MAX_ALTITUDE_M)
        if hs[0] == hs[1]:
            hs[1] = hs[0] + self.DH
            hs[2] = hs[1] + self.DH
        if hs[2] == hs[1]:
            hs[1] = hs[2] - self.DH
            hs[0] = hs[1] - self.DH
        mc = mathieu_coefficients(self.vehicle, ms[:, None], hs[None, :], self.alpha_deg)
        self.grid = (ms, hs, np.asarray(mc.N_betaf, float), np.asarray(mc.L_betaf, float))

    def at(self, mach, alt):
        if self.grid is None or not (self.grid[0][0] <= mach <= self.grid[0][-1] and self.grid[1][0] <= alt <= self.grid[1][-1]):
            self._build(mach, alt)
        ms, hs, nf, lf = self.grid
        i = min(max(int(np.searchsorted(ms, mach) - 1), 0), 1)
        j = min(max(int(np.searchsorted(hs, alt) - 1), 0), 1)
        u = (mach - ms[i]) / (ms[i + 1] - ms[i])
        v = (alt - hs[j]) / (hs[j + 1] - hs[j])
        w = ((1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v)

        def bil(a):
            return float(w[0] * a[i, j] + w[1] * a[i + 1, j] + w[2] * a[i, j + 1] + w[3] * a[i + 1, j + 1])

        return bil(nf), bil(lf)


# ---------------------------------------------------------------------------------------------
# the run loop
# ---------------------------------------------------------------------------------------------


def _run_loop(fdm, n_steps, dt_s, *, g, parametric, coeff_fn, update_every, beta_limit_rad,
              paper=None, stop_on_script_end=False, record_every=1, pitch_sas=None, alpha_limit_rad=None):
    """Step JSBSim n_steps times (or until the script ends) and return the recorded arrays.

    ``g``: list of the modulation per step (or None: no injection); ``coeff_fn(mach, alt)`` ->
    (N_coef, L_coef) [N m per unit g (per rad of beta if parametric)], re-evaluated every
    ``update_every`` steps; ``paper``: the compensation constants or None.
    """
    jm = _jm()
    read_paths = [p for _, p, _ in _RECORD]
    write_paths = [jm.INJECTED_ROLL_MOMENT_PROP, jm.INJECTED_YAW_MOMENT_PROP]
    if paper is not None:
        read_paths += list(_PAPER_READ)
        write_paths += [jm.INJECTED_PITCH_MOMENT_PROP] + [jm.INJECTED_FORCE_PROPS[a] for a in "xyz"]
    nodes = _nodes(fdm, read_paths + write_paths)
    getters = [nodes[p].get_double_value for _, p, _ in _RECORD]
    (g_beta, g_alpha, g_p, g_q, g_r, g_phi, g_theta, g_psi, g_h, g_mach, g_qbar) = getters
    set_L = nodes[jm.INJECTED_ROLL_MOMENT_PROP].set_double_value
    set_N = nodes[jm.INJECTED_YAW_MOMENT_PROP].set_double_value
    run = fdm.run
    n_max = n_max_total = int(n_steps)
    stride = max(1, int(record_every))
    cols = [[0.0] * (n_max // stride + 2) for _ in range(len(COLUMNS))]
    i = 0
    next_rec = 0
    (c_t, c_beta, c_alpha, c_p, c_q, c_r, c_phi, c_theta, c_psi, c_h, c_mach, c_qbar, c_L, c_N) = cols
    lim = float(beta_limit_rad)
    alim = math.inf if alpha_limit_rad is None else float(alpha_limit_rad)
    alpha0 = g_alpha()  # the limit applies to the departure from the initial alpha
    inject = g is not None
    cN = cL = 0.0
    next_update = 0
    diverged = False
    script_ended = False
    sin, cos = math.sin, math.cos

    def record(i, n, b, Li, Ni):
        """Fill row ``i`` (step ``n``) of the record; return its alpha [rad]."""
        c_t[i] = n * dt_s
        c_beta[i] = b
        c_alpha[i] = alpha = g_alpha()
        c_p[i] = g_p()
        c_q[i] = g_q()
        c_r[i] = g_r()
        c_phi[i] = g_phi()
        c_theta[i] = g_theta()
        c_psi[i] = g_psi()
        c_h[i] = g_h()
        c_mach[i] = g_mach()
        c_qbar[i] = g_qbar()
        c_L[i] = Li
        c_N[i] = Ni
        return alpha

    if paper is not None:
        g_pi = nodes["velocities/pi-rad_sec"].get_double_value
        g_qi = nodes["velocities/qi-rad_sec"].get_double_value
        g_ri = nodes["velocities/ri-rad_sec"].get_double_value
        g_fx = nodes["forces/fbx-aero-lbs"].get_double_value
        g_fy = nodes["forces/fby-aero-lbs"].get_double_value
        g_fz = nodes["forces/fbz-aero-lbs"].get_double_value
        g_my = nodes["moments/m-aero-lbsft"].get_double_value
        set_M = nodes[jm.INJECTED_PITCH_MOMENT_PROP].set_double_value
        set_Fx = nodes[jm.INJECTED_FORCE_PROPS["x"]].set_double_value
        set_Fy = nodes[jm.INJECTED_FORCE_PROPS["y"]].set_double_value
        set_Fz = nodes[jm.INJECTED_FORCE_PROPS["z"]].set_double_value
        g_ad = nodes["aero/alphadot-rad_sec"].get_double_value
        g_lx = nodes["moments/l-aero-lbsft"].get_double_value
        roll_free = paper["roll"] == "free"
        Ixx, Iyy, Izz, Ixz = paper["inertia"]
        alpha_hold = paper["alpha_rad"]
        kp_alpha = Iyy * paper["alpha_hold_omega"] ** 2
        kd_alpha = Iyy * 2.0 * paper["alpha_hold_zeta"] * paper["alpha_hold_omega"]
        GN, GE, GD = paper["G_ned"]
        WN, WE, WD = paper["w_ned"]
        lbf, lbfft = _LBF_N, _LBFFT_NM
    pitch = pitch_sas is not None
    if pitch:
        set_E = _nodes(fdm, [jm.CHANNEL_CMD_PROPS["elevator"]])[jm.CHANNEL_CMD_PROPS["elevator"]].set_double_value
        e0, ka, kq, a0, q0 = (pitch_sas[k] for k in ("elevator_deg", "k_alpha_deg_per_rad", "k_q_deg_per_rad_s",
                                                     "alpha_rad", "q_rad_s"))
    if paper is None:
        # fast path: segments of ``stride`` steps between recorded rows; inside a segment only
        # beta is read, the two moments written and JSBSim stepped
        n = 0
        ended = False
        while n < n_max and not diverged and not ended:
            if inject and n >= next_update:
                cN, cL = coeff_fn(g_mach(), g_h() * _FT_M)
                next_update += update_every
            b = g_beta()
            if not (-lim < b < lim):  # also catches NaN
                diverged = True
            if inject:
                gb = g[n] * b if parametric else g[n]
                Ni = cN * gb
                Li = cL * gb
                set_N(Ni)
                set_L(Li)
            else:
                Ni = Li = 0.0
            if pitch:
                set_E(e0 + ka * (g_alpha() - a0) + kq * (g_q() - q0))
            alpha = record(i, n, b, Li, Ni)
            i += 1
            if diverged or not (-alim < alpha - alpha0 < alim):
                diverged = True
                break
            if not run() and stop_on_script_end:
                ended = True
                break
            seg_end = min(n + stride, n_max)  # coefficient updates happen at recorded rows
            m = n + 1
            for m in range(n + 1, seg_end):
                b = g_beta()
                if not (-lim < b < lim):
                    break
                if inject:
                    gb = g[m] * b if parametric else g[m]
                    set_N(cN * gb)
                    set_L(cL * gb)
                if pitch:
                    set_E(e0 + ka * (g_alpha() - a0) + kq * (g_q() - q0))
                if not run() and stop_on_script_end:
                    ended = True
                    break
            else:
                m = seg_end
            n = m  # the next row is at step m (the diverged state is recorded there, then stop)
        script_ended = ended
        n_max = 0  # skip the generic loop
    for n in range(n_max):
        b = g_beta()
        if not (-lim < b < lim):  # also catches NaN
            diverged = True
            if i < len(c_t):  # keep the state that crossed the limit as the last row
                for col, get in zip(cols[1:12], getters):
                    col[i] = get()
                c_t[i] = n * dt_s
                c_L[i] = c_N[i] = 0.0
                i += 1
            break
        if inject:
            if n == next_update:
                cN, cL = coeff_fn(g_mach(), g_h() * _FT_M)
                next_update += update_every
            gn = g[n]
            if parametric:
                Ni = cN * gn * b
                Li = cL * gn * b
            else:
                Ni = cN * gn
                Li = cL * gn
        else:
            Ni = Li = 0.0
        if paper is not None:
            ph = g_phi(); th = g_theta(); ps = g_psi()
            sph = sin(ph); cph = cos(ph); sth = sin(th); cth = cos(th); sps = sin(ps); cps = cos(ps)
            r11 = cth * cps; r12 = cth * sps; r13 = -sth
            r21 = sph * sth * cps - cph * sps; r22 = sph * sth * sps + cph * cps; r23 = sph * cth
            r31 = cph * sth * cps + sph * sps; r32 = cph * sth * sps - sph * cps; r33 = cph * cth
            wx = r11 * WN + r12 * WE + r13 * WD
            wy = r21 * WN + r22 * WE + r23 * WD
            wz = r31 * WN + r32 * WE + r33 * WD
            pw = g_pi(); qw = g_qi(); rw = g_ri()
            ux = pw - wx; uy = qw - wy; uz = rw - wz
            hx = Ixx * pw - Ixz * rw; hy = Iyy * qw; hz = Izz * rw - Ixz * pw
            cx = uy * wz - uz * wy; cy = uz * wx - ux * wz; cz = ux * wy - uy * wx
            # JSBSim's aero outputs read now belong to the start of the previous step: extrapolate
            # them linearly to this step's start (second-order cancellation)
            lx = g_lx(); my = g_my(); fx = g_fx(); fy = g_fy(); fz = g_fz()
            if n:
                lx_e = 2.0 * lx - lx_prev; my_e = 2.0 * my - my_prev
                fx_e = 2.0 * fx - fx_prev; fy_e = 2.0 * fy - fy_prev; fz_e = 2.0 * fz - fz_prev
            else:
                lx_e = lx; my_e = my; fx_e = fx; fy_e = fy; fz_e = fz
            lx_prev = lx; my_prev = my; fx_prev = fx; fy_prev = fy; fz_prev = fz
            if roll_free:
                set_L(Li + (qw * hz - rw * hy) - (Ixx * cx - Ixz * cz))
            else:  # the whole roll moment cancelled: p_rel' = 0, phi stays 0
                Li = 0.0
                set_L((qw * hz - rw * hy) - (Ixx * cx - Ixz * cz) - lx_e * lbfft)
            set_M((rw * hx - pw * hz) - Iyy * cy - my_e * lbfft
                  - kp_alpha * (g_alpha() - alpha_hold) - kd_alpha * g_ad())
            set_N(Ni + (pw * hy - qw * hx) - (Izz * cz - Ixz * cx))
            set_Fx(r11 * GN + r12 * GE + r13 * GD - fx_e * lbf)
            set_Fy(r21 * GN + r22 * GE + r23 * GD - fy_e * lbf)
            set_Fz(r31 * GN + r32 * GE + r33 * GD - fz_e * lbf)
        elif inject:
            set_N(Ni)
            set_L(Li)
        if n == next_rec:
            alpha = record(i, n, b, Li, Ni)
            i += 1
            next_rec += stride
            if not (-alim < alpha - alpha0 < alim):
                diverged = True
                break
        if not run() and stop_on_script_end:
            script_ended = True
            break
    if not diverged and not script_ended and i < len(c_t) and (i == 0 or c_t[i - 1] < n_max_total * dt_s - 1e-12):
        # the state at the end of the run (no moment acts after it)
        for col, get in zip(cols[1:12], getters):
            col[i] = get()
        c_t[i] = n_max_total * dt_s
        c_L[i] = c_N[i] = 0.0
        i += 1
    n_rec = i
    out = {}
    for (name, _, fac), col in zip((("time_s", None, 1.0),) + _RECORD + (("L_injected_Nm", None, 1.0), ("N_injected_Nm", None, 1.0)), cols):
        arr = np.array(col[:n_rec], dtype=float)
        out[name] = arr * fac if fac != 1.0 else arr
    # a state that turned non-finite: cut the record there
    finite = np.ones(n_rec, dtype=bool)
    for name in COLUMNS:
        finite &= np.isfinite(out[name])
    if not finite.all():
        first = int(np.flatnonzero(~finite)[0])
        out = {k: v[:first] for k, v in out.items()}
        diverged = True
    return out, diverged, script_ended


def _history(out, diverged, attrs, spec, growth_window_s):
    """The time history of a run with its metadata: divergence, drift and growth rate."""
    df = _frame(out)
    attrs["diverged"] = bool(diverged)
    attrs["diverged_time_s"] = float(df["time_s"].iloc[-1]) if diverged and len(df) else None
    attrs.update(_drift_attrs(df))
    attrs.update(_growth_attrs(df, spec.periodic_freq_hz if spec is not None else None, growth_window_s))
    df.attrs.update(_jsonable(attrs))
    return df


def _frame(out):
    return pd.DataFrame({c: out[c] for c in COLUMNS})


def _growth_attrs(df, freq_hz, window_s=None):
    from hsv_jsbsim.stability.growth import GrowthWarning, estimate_growth

    res = {"k_log10_per_s": float("nan"), "k_method": None, "k_too_short": True, "k_spread_log10_per_s": float("nan"),
           "k_r_squared": float("nan"), "k_note": ""}
    if len(df) < 8:
        res["k_note"] = "record too short"
        return res
    if window_s is None:
        window_s = auto_growth_window(df["time_s"].to_numpy(), df["beta_deg"].to_numpy())
    res["k_window_s"] = [float(window_s[0]), float(window_s[1])] if window_s is not None else None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GrowthWarning)
            est = estimate_growth(df["time_s"].to_numpy(), df["beta_deg"].to_numpy(), freq_hz=freq_hz, window_s=window_s)
    except InputError as exc:
        if freq_hz is None:
            res["k_note"] = str(exc)
            return res
        # too few forcing periods for the one-period map (a fast decay into round-off, or an
        # early divergence): the state-norm fit over the same window, and the note says so
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", GrowthWarning)
                est = estimate_growth(df["time_s"].to_numpy(), df["beta_deg"].to_numpy(), freq_hz=None,
                                      window_s=window_s)
        except InputError as exc2:
            res["k_note"] = f"{exc}; state-norm fit: {exc2}"
            return res
        res["k_note"] = f"state-norm fit: {exc}"
    res.update(k_log10_per_s=float(est.k_log10_per_s), k_method=est.method, k_too_short=bool(est.too_short),
               k_spread_log10_per_s=float(est.spread_log10_per_s), k_r_squared=float(est.r_squared),
               k_n_periods=float(est.n_periods))
    return res


#: The default growth-rate window starts where |beta| first reaches this fraction of its maximum
#: (skips a quiet start before a scripted kick) and ends where it last exceeds
#: :data:`GROWTH_WINDOW_FLOOR` of it (skips a decay into round-off).
GROWTH_WINDOW_START = 1e-3
GROWTH_WINDOW_FLOOR = 1e-6  # JSBSim's beta has a round-off floor near 1e-8 deg


def auto_growth_window(time_s, beta):
    """The default (start, end) [s] of the growth-rate fit of a record, or None for the whole
    record (see :data:`GROWTH_WINDOW_START`, :data:`GROWTH_WINDOW_FLOOR`)."""
    b = np.abs(np.asarray(beta, dtype=float))
    t = np.asarray(time_s, dtype=float)
    if b.size == 0 or not np.isfinite(b).all() or b.max() == 0.0:
        return None
    top = b.max()
    start = int(np.flatnonzero(b >= GROWTH_WINDOW_START * top)[0])
    end = int(np.flatnonzero(b >= GROWTH_WINDOW_FLOOR * top)[-1])
    if start == 0 and end == b.size - 1:
        return None
    if end - start < 8:
        return None
    return (float(t[start]), float(t[end]))


def _drift_attrs(df):
    if len(df) == 0:
        return {}
    return {
        "altitude_drift_m": float(df["altitude_m"].iloc[-1] - df["altitude_m"].iloc[0]),
        "mach_drift": float(df["mach"].iloc[-1] - df["mach"].iloc[0]),
        "alpha_drift_deg": float(df["alpha_deg"].iloc[-1] - df["alpha_deg"].iloc[0]),
        "altitude_max_dev_m": float(np.max(np.abs(df["altitude_m"] - df["altitude_m"].iloc[0]))),
        "mach_max_dev": float(np.max(np.abs(df["mach"] - df["mach"].iloc[0]))),
        "alpha_max_dev_deg": float(np.max(np.abs(df["alpha_deg"] - df["alpha_deg"].iloc[0]))),
    }


def _check_condition(ref, altitude_m, mach, alpha_deg, beta0_deg):
    from hsv_jsbsim.aero.atmosphere import check_altitude

    for name, v in (("altitude_m", altitude_m), ("mach", mach), ("alpha_deg", alpha_deg), ("beta0_deg", beta0_deg)):
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(float(v)):
            raise InputError(f"{name} must be a finite number, got {v!r}")
    check_altitude(altitude_m)
    env = aircraft_envelope(ref.xml_path)
    if env is not None:
        for name, v, key in (("mach", mach, "mach"), ("alpha_deg", alpha_deg, "alpha_deg"), ("beta0_deg", beta0_deg, "beta_deg")):
            lo, hi = env[key]
            if not (lo <= float(v) <= hi):
                raise InputError(f"{name}={v!r} is outside the aero database of aircraft {ref.name!r} "
                                 f"[{lo:g}, {hi:g}]")


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, (np.floating, np.integer)):
            v = v.item()
        elif isinstance(v, np.bool_):
            v = bool(v)
        elif isinstance(v, dict):
            v = _jsonable(v)
        elif isinstance(v, (tuple, np.ndarray)):
            v = [x.item() if hasattr(x, "item") else x for x in np.asarray(v).ravel()] if isinstance(v, np.ndarray) else list(v)
        elif isinstance(v, Path):
            v = str(v)
        out[k] = v
    return out


def simulate(vehicle_or_aircraft, altitude_m, mach, alpha_deg=0.0, beta0_deg=1.0, duration_s=20.0, dt_s=0.001,
             fluctuation=None, seed=None, assumptions="full", *, root_dir=None, beta_limit_deg=DEFAULT_BETA_LIMIT_DEG,
             hold_mach=False, growth_window_s=None, paper_roll="auto", record_every=None, pitch_hold=True,
             alpha_limit_deg=DEFAULT_ALPHA_LIMIT_DEG, fdm_pool=None) -> pd.DataFrame:
    """Fly the vehicle's JSBSim aircraft from a trimmed condition with an initial sideslip.

    Parameters
    ----------
    vehicle_or_aircraft : Vehicle, str or path
        See :func:`resolve_aircraft`.
    altitude_m, mach : float
        Initial altitude [m] (0-86 km) and Mach number (inside the aircraft's tables).
    alpha_deg : float
        Angle of attack [deg]: the trim's starting guess (``"full"``) or the held value (``"paper"``).
    beta0_deg : float
        Initial sideslip [deg] (positive: wind from the right).
    duration_s, dt_s : float
        Simulated time and JSBSim step [s].
    fluctuation : dict or None
        The injected fluctuation, e.g. ``{"model": "sine", "freq_hz": 1.0, "scale": 1.0}``;
        keys in :class:`hsv_jsbsim.prms.signals.FluctuationSpec`.  None: no injection.
    seed : int or None
        Seeds the broadband process and random multi-sine phases.
    assumptions : {"full", "paper"}
        The whole 6-DOF model with the vehicle's SAS, or the paper's simplifications (module doc).
    root_dir : path, optional
        JSBSim root to use or write the aircraft in.
    beta_limit_deg : float
        |beta| beyond which the run stops and is flagged diverged (checked every step).
    alpha_limit_deg : float or None
        Departure of alpha from its initial value beyond which the run stops and is flagged
        diverged (checked at every recorded row; None: no limit).
    fdm_pool : FDMPool, optional
        Reuse a loaded FDM of this aircraft from the pool (and return it there after the run)
        instead of loading the aircraft again: for many runs in one process (Monte Carlo
        workers). The results are the same as with a fresh FDM.
    hold_mach : bool
        ``"full"`` only: a constant forward force equal to the trim drag.
    growth_window_s : (float, float), optional
        Time window of the growth-rate fit (default :func:`auto_growth_window`: the whole
        record unless beta starts at zero or decays into round-off).
    pitch_hold : bool
        ``"full"`` only: the pitch stability augmentation through the elevator channel (on by
        default; the default vehicle is statically unstable in pitch, see
        :data:`PITCH_SAS_OMEGA_RAD_S`).  Gains from the trim's own pitch derivatives
        (:func:`pitch_sas_gains`).
    record_every : int, optional
        Steps between recorded rows (beta is checked against the limit every step); default
        :func:`default_record_every`: every 10 ms of simulated time or 50 rows per period of the
        fastest forcing, whichever is finer.
    paper_roll : {"auto", "frozen", "free"}
        ``"paper"`` only: how the paper's phi ~ 0 is met; ``"auto"`` (default) is ``"frozen"``
        at alpha_deg = 0 and ``"free"`` otherwise.  ``"frozen"`` cancels the
        whole roll moment (aerodynamic and injected), so p = phi = 0 and JSBSim integrates
        beta'' = -(N_beta0 + scale N_betaf g(t)) cos(alpha0) beta / Iz: exactly the paper's
        Mathieu equation at alpha0 = 0 (its cases); at alpha0 != 0 it lacks the paper's
        -alpha0 L_beta/Ix term.  ``"free"`` lets the vehicle roll (p' = L/Ix) and keeps that
        term; with this vehicle's small Ix the roll rate is about 400 beta rad/s and the body
        spins up within seconds once beta passes ~0.5 deg, so use it with small beta only
        (the body's roll rate, not the equation, limits it: the gyroscopic compensation acts
        one step late).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, one row every ``record_every`` steps and the final state;
        ``attrs``: ``diverged``,
        ``diverged_time_s``, ``altitude_drift_m``, ``mach_drift``, ``alpha_drift_deg`` (and
        their maximum deviations), ``k_log10_per_s`` (:func:`hsv_jsbsim.stability.growth.estimate_growth`,
        stroboscopic for a single forcing frequency, else the norm fit) with ``k_method``,
        ``k_too_short``, the trim (``alpha_trim_deg``, ``elevator_trim_deg`` ...), the
        fluctuation coefficients at the start (``N_betaf_Nm``, ``L_betaf_Nm``), the run inputs.
    """
    if assumptions not in ASSUMPTIONS:
        raise InputError(f"unknown assumptions {assumptions!r}; choose one of {ASSUMPTIONS}")
    for name, v in (("duration_s", duration_s), ("dt_s", dt_s), ("beta_limit_deg", beta_limit_deg)):
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number, got {v!r}") from None
        if not (math.isfinite(fv) and fv > 0):
            raise InputError(f"{name} must be positive, got {v!r}")
    if dt_s > 0.1:
        raise InputError(f"dt_s={dt_s!r} s is too coarse for a JSBSim run (at most 0.1 s)")
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    if spec is not None:
        spec.check_dt(float(dt_s))
    if paper_roll not in ("auto", "frozen", "free"):
        raise InputError(f"paper_roll must be 'auto', 'frozen' or 'free', got {paper_roll!r}")
    if paper_roll == "auto":
        paper_roll = "frozen" if float(alpha_deg) == 0.0 else "free"
    if hold_mach and assumptions == "paper":
        raise InputError("hold_mach applies to assumptions='full' (the paper mode holds Mach by itself)")
    n_steps = int(round(float(duration_s) / float(dt_s)))
    if n_steps < 1:
        raise InputError(f"duration_s={duration_s!r} is shorter than one step of dt_s={dt_s!r}")
    record_every = _record_every(record_every, float(dt_s), spec)
    ref = resolve_aircraft(vehicle_or_aircraft, assumptions, root_dir)
    _check_condition(ref, altitude_m, mach, alpha_deg, beta0_deg)
    if spec is not None and ref.vehicle is None:
        raise InputError(f"aircraft {ref.name!r} has no known vehicle: the fluctuation coefficients need one")

    jm = _jm()
    if fdm_pool is not None:
        fdm, snapshot = fdm_pool.acquire(ref)
    else:
        fdm = _load(ref)
    fdm.set_dt(float(dt_s))
    _set_integrators(fdm)
    _nodes(fdm, list(_TRIM_READ) + [p for _, p, _ in _RECORD] + list(_PAPER_READ)
           + [jm.CHANNEL_CMD_PROPS["elevator"], jm.SWITCH_DAMPING_PROP, jm.SWITCH_SIDE_FORCE_PROP,
              jm.SAS_ROLL_HOLD_ON_PROP, jm.SAS_YAW_DAMPER_ON_PROP, *jm.INJECTED_MOMENT_PROPS.values(),
              *jm.INJECTED_FORCE_PROPS.values()])
    paper = None
    pitch_sas = None
    fcs_pitch = getattr(jm, "PITCH_SAS_PROPS", None) or {}
    pm = fdm.get_property_manager()
    has_fcs_pitch = bool(fcs_pitch) and all(pm.hasNode(p) for p in fcs_pitch.values())
    if has_fcs_pitch:
        fdm[fcs_pitch["enabled"]] = 0.0  # on only below, with this trim's gains
    if assumptions == "paper":
        fdm[jm.SWITCH_DAMPING_PROP] = 0.0
        fdm[jm.SWITCH_SIDE_FORCE_PROP] = 0.0
        # the paper has no SAS: every lateral loop off (those the aircraft has)
        for key in ("roll_hold_enabled", "yaw_damper_enabled", "sideslip_feedback_enabled",
                    "aileron_rudder_interconnect_enabled"):
            prop = jm.SAS_PROPS.get(key)
            if prop is not None and pm.hasNode(prop):
                fdm[prop] = 0.0
        trim, g_ned, w_ned = _trim_paper(fdm, float(altitude_m), float(mach), float(alpha_deg))
        inertia = tuple(fdm[f"inertia/{c}-slugs_ft2"] * _SLUGFT2_KGM2 for c in ("ixx", "iyy", "izz", "ixz"))
        omega = min(ALPHA_HOLD_OMEGA_RAD_S, 0.3 / float(dt_s))
        paper = {"G_ned": tuple(g_ned), "w_ned": tuple(w_ned), "inertia": inertia,
                 "alpha_rad": math.radians(float(alpha_deg)), "alpha_hold_omega": omega,
                 "alpha_hold_zeta": ALPHA_HOLD_ZETA, "roll": paper_roll}
        trim["paper_roll"] = paper_roll
        trim["alpha_hold_omega_rad_s"] = omega
        q0 = _arc_q(fdm)
        _set_ic(fdm, float(altitude_m), float(mach), float(alpha_deg), float(beta0_deg), q0)
    else:
        trim = _trim_full(fdm, float(altitude_m), float(mach), float(alpha_deg), hold_mach)
        q0 = _arc_q(fdm)
        _set_ic(fdm, float(altitude_m), float(mach), trim["alpha_trim_deg"], float(beta0_deg), q0)
        if pitch_hold:
            gains = pitch_sas_gains(trim["dqdot_dalpha_per_s2_deg"], trim["dqdot_delevator_per_s2_deg"])
            trim.update(pitch_sas_k_alpha_deg_per_rad=gains["k_alpha_deg_per_rad"],
                        pitch_sas_k_q_deg_per_rad_s=gains["k_q_deg_per_rad_s"])
            fcs_props = fcs_pitch
            if has_fcs_pitch:
                # the aircraft's own pitch SAS (FCS, no Python per step), with this trim's gains:
                # elevator = cmd + kalpha (alpha - alpha_cmd) + kq sqrt(qbar_ref/qbar) q  [deg]
                fdm[fcs_props["enabled"]] = 1.0
                fdm[fcs_props["alpha_command_deg"]] = trim["alpha_trim_deg"]
                fdm[fcs_props["kalpha_deg_per_deg"]] = gains["k_alpha_deg_per_rad"] / _R2D
                fdm[fcs_props["kq_deg_per_deg_s"]] = gains["k_q_deg_per_rad_s"] / _R2D
                fdm[fcs_props["qbar_ref_Pa"]] = fdm["aero/qbar-psf"] * _PSF_PA
                fdm[jm.CHANNEL_CMD_PROPS["elevator"]] = trim["elevator_trim_deg"] - gains["k_q_deg_per_rad_s"] * q0
                trim["pitch_sas_impl"] = "fcs"
            else:
                pitch_sas = {"elevator_deg": trim["elevator_trim_deg"], "alpha_rad": math.radians(trim["alpha_trim_deg"]),
                             "q_rad_s": q0, **gains}
                trim["pitch_sas_impl"] = "python"
            _set_ic(fdm, float(altitude_m), float(mach), trim["alpha_trim_deg"], float(beta0_deg), q0)
        trim["pitch_hold"] = bool(pitch_hold)

    attrs = {"assumptions": assumptions, "aircraft": ref.name, "aircraft_root": str(ref.root_dir),
             "altitude_m": float(altitude_m), "mach": float(mach), "alpha_deg": float(alpha_deg),
             "beta0_deg": float(beta0_deg), "duration_s": float(duration_s), "dt_s": float(dt_s),
             "seed": seed, "fluctuation": None, "integrator_rotational": ADAMS_BASHFORTH_2,
             "integrator_rotational_name": "Adams-Bashforth 2", **trim}
    g = None
    coeff_fn = None
    update_every = n_steps + 1
    parametric = True
    if spec is not None:
        alpha_c = trim["alpha_trim_deg"]
        tau = spec.tau_s
        if spec.model == "broadband" and tau is None:
            tau = broadband_tau_s(ref.vehicle, float(mach), float(altitude_m), alpha_c)
        g = synthesise(spec, n_steps, float(dt_s), seed=seed, tau_s=tau).tolist()
        coeffs = _Coefficients(ref.vehicle, alpha_c)
        parametric = spec.parametric
        nb0, lb0 = coeffs.at(float(mach), float(altitude_m))
        if parametric:
            amp = (spec.scale, spec.scale)
        else:
            beta_ref = math.radians(spec.beta_ref_deg if spec.beta_ref_deg is not None else float(beta0_deg))
            amp = (spec.scale * beta_ref, spec.scale * beta_ref)
        fixed_n = spec.N_amplitude_Nm
        fixed_l = spec.L_amplitude_Nm
        if assumptions == "paper" or spec.update_interval_s is None:
            const = (fixed_n if fixed_n is not None else amp[0] * nb0, fixed_l if fixed_l is not None else amp[1] * lb0)

            def coeff_fn(m, h, _c=const):
                return _c
        else:
            update_every = max(1, int(round(spec.update_interval_s / float(dt_s))))

            def coeff_fn(m, h):
                nb, lb = coeffs.at(m, h)
                return (fixed_n if fixed_n is not None else amp[0] * nb, fixed_l if fixed_l is not None else amp[1] * lb)
        attrs["fluctuation"] = _jsonable({k: v for k, v in spec.__dict__.items() if k != "extra"})
        attrs.update(N_betaf_Nm=nb0, L_betaf_Nm=lb0, tau_s=tau, update_every_steps=update_every)

    out, diverged, _ = _run_loop(fdm, n_steps, float(dt_s), g=g, parametric=parametric, coeff_fn=coeff_fn,
                                 update_every=update_every, record_every=record_every,
                                 beta_limit_rad=math.radians(float(beta_limit_deg)), paper=paper,
                                 pitch_sas=pitch_sas,
                                 alpha_limit_rad=None if alpha_limit_deg is None else math.radians(float(alpha_limit_deg)))
    if fdm_pool is not None:
        fdm_pool.release(ref, fdm, snapshot)
    return _history(out, diverged, attrs, spec, growth_window_s)


RECORD_INTERVAL_S = 0.01
ROWS_PER_PERIOD = 50


def default_record_every(dt_s, max_freq_hz=None) -> int:
    """Steps between recorded rows: every :data:`RECORD_INTERVAL_S` of simulated time, or
    :data:`ROWS_PER_PERIOD` rows per period of ``max_freq_hz``, whichever is finer (at least 1)."""
    interval = RECORD_INTERVAL_S
    if max_freq_hz:
        interval = min(interval, 1.0 / (ROWS_PER_PERIOD * max_freq_hz))
    return max(1, int(math.floor(interval / dt_s + 1e-9)))


def _record_every(record_every, dt_s, spec):
    if record_every is None:
        fmax = spec.max_freq_hz if spec is not None else None
        if spec is not None and spec.model == "broadband":
            return 1
        return default_record_every(dt_s, fmax)
    try:
        r = int(record_every)
    except (TypeError, ValueError):
        raise InputError(f"record_every must be a positive integer, got {record_every!r}") from None
    if r < 1 or r != record_every:
        raise InputError(f"record_every must be a positive integer, got {record_every!r}")
    return r


def broadband_tau_s(vehicle, mach, altitude_m, alpha_deg=0.0):
    """Correlation time tau = F^1.433 delta*/U_e [s] of the Laganelli-Wolfe spectrum for the
    broadband model, at the windward lateral face.

    Uses ``fluctuation.correlation_time_s`` when the aero module provides it; otherwise raises
    InputError asking for ``tau_s`` in the fluctuation dict.
    """
    from hsv_jsbsim.prms import levels as fl

    fn = getattr(fl, "correlation_time_s", None)
    if fn is None:
        raise InputError("broadband fluctuation needs 'tau_s' [s] (the Laganelli-Wolfe correlation time "
                         "F^1.433 delta*/U_e): this build's fluctuation module has no correlation_time_s")
    return float(np.asarray(fn(vehicle, mach, altitude_m, alpha_deg)).max())


# ---------------------------------------------------------------------------------------------
# JSBSim scripts
# ---------------------------------------------------------------------------------------------


def run_script(script_path, fluctuation=None, seed=None, *, root_dir=None, beta_limit_deg=DEFAULT_BETA_LIMIT_DEG,
               duration_s=None, record_every=None, growth_window_s=None) -> pd.DataFrame:
    """Run a JSBSim script with the fluctuation hook active; return the time history.

    The script's aircraft is loaded from ``root_dir`` (default: the repository, the folder that
    holds ``scripts/``).  JSBSim's dt and end time come from the script (``duration_s`` cuts it
    shorter); the rotational integrators are set to Adams-Bashforth 2 after loading.  The
    fluctuation coefficients follow the current Mach and altitude (``update_interval_s``).
    """
    import jsbsim

    p = Path(script_path)
    if not p.is_file():
        raise InputError(f"no JSBSim script {str(p)!r}")
    root = Path(root_dir) if root_dir is not None else (p.resolve().parent.parent if p.resolve().parent.name == "scripts" else _REPO_ROOT)
    spec = FluctuationSpec.from_dict(fluctuation) if fluctuation is not None else None
    text = p.read_text()
    m = re.search(r'<use\s+aircraft="([^"]+)"', text)
    if not m:
        raise InputError(f"script {str(p)!r} names no aircraft (<use aircraft=...>)")
    name = m.group(1)
    xml = root / "aircraft" / name / f"{name}.xml"
    if not xml.is_file():
        raise InputError(f"script {str(p)!r} uses aircraft {name!r} but {str(xml)!r} does not exist")
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_debug_level(0)
    try:
        ok = fdm.load_script(str(p.resolve()))
    except Exception as exc:
        raise InputError(f"JSBSim could not load script {str(p)!r}: {exc}") from None
    if not ok:
        raise InputError(f"JSBSim could not load script {str(p)!r} or its aircraft {name!r} (load_script returned False)")
    _set_integrators(fdm)
    if not fdm.run_ic():
        raise InputError(f"JSBSim refused the initial conditions of script {str(p)!r}")
    dt = fdm.get_delta_t()
    end = None
    me = re.search(r'<run\b[^>]*\bend="([^"]+)"', text)
    if me:
        end = float(me.group(1))
    if duration_s is not None:
        end = float(duration_s) if end is None else min(end, float(duration_s))
    if end is None:
        raise InputError(f"script {str(p)!r} has no <run end=...> and no duration_s was given")
    n_steps = int(round(end / dt)) + 1
    record_every = _record_every(record_every, dt, spec)
    g = coeff_fn = None
    update_every = n_steps + 1
    parametric = True
    attrs = {"script": str(p), "aircraft": name, "aircraft_root": str(root), "dt_s": float(dt), "seed": seed,
             "fluctuation": None, "integrator_rotational": ADAMS_BASHFORTH_2,
             "integrator_rotational_name": "Adams-Bashforth 2"}
    if spec is not None:
        spec.check_dt(dt)
        from hsv_jsbsim.vehicle.geometry import available_vehicles, load_vehicle

        base = name[: -len("_paper")] if name.endswith("_paper") else name
        if base not in available_vehicles():
            raise InputError(f"script aircraft {name!r} has no known vehicle: the fluctuation coefficients need one")
        vehicle = load_vehicle(base)
        alpha0 = fdm["aero/alpha-deg"]
        tau = spec.tau_s
        if spec.model == "broadband" and tau is None:
            tau = broadband_tau_s(vehicle, fdm["velocities/mach"], fdm["position/h-sl-ft"] * _FT_M, alpha0)
        g = synthesise(spec, n_steps, dt, seed=seed, tau_s=tau).tolist()
        coeffs = _Coefficients(vehicle, alpha0)
        parametric = spec.parametric
        beta_ref = math.radians(spec.beta_ref_deg if spec.beta_ref_deg is not None else 1.0)
        amp = spec.scale if parametric else spec.scale * beta_ref
        ui = spec.update_interval_s
        update_every = n_steps + 1 if ui is None else max(1, int(round(ui / dt)))

        def coeff_fn(mach, alt):
            nb, lb = coeffs.at(mach, alt)
            return (spec.N_amplitude_Nm if spec.N_amplitude_Nm is not None else amp * nb,
                    spec.L_amplitude_Nm if spec.L_amplitude_Nm is not None else amp * lb)
        attrs["fluctuation"] = _jsonable({k: v for k, v in spec.__dict__.items() if k != "extra"})
        attrs["tau_s"] = tau
    out, diverged, ended = _run_loop(fdm, n_steps, dt, g=g, parametric=parametric, coeff_fn=coeff_fn,
                                     update_every=update_every, record_every=record_every,
                                     beta_limit_rad=math.radians(float(beta_limit_deg)), paper=None,
                                     stop_on_script_end=True)
    return _history(out, diverged, attrs, spec, growth_window_s)


# ---------------------------------------------------------------------------------------------
# saving
# ---------------------------------------------------------------------------------------------


def save_history(df: pd.DataFrame, path) -> Path:
    """Write a time history to ``.csv`` or ``.parquet`` with its ``attrs``.

    Parquet keeps ``attrs`` in the file's metadata; CSV gets them in a sidecar
    ``<path>.json``.  The file is written to a temporary name and renamed (nothing
    half-written on error).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise InputError(f"output {str(p)!r} must end in .csv or .parquet")
    if not p.parent.exists():
        raise InputError(f"output folder {str(p.parent)!r} does not exist")
    tmp = p.with_name(p.name + ".tmp")
    meta = json.dumps(_jsonable(dict(df.attrs)), default=str)
    if suffix == ".csv":
        df.to_csv(tmp, index=False, float_format="%.12g")
        side = p.with_name(p.name + ".json")
        side_tmp = side.with_name(side.name + ".tmp")
        side_tmp.write_text(meta)
        tmp.replace(p)
        side_tmp.replace(side)
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(df, preserve_index=False)
        md = dict(table.schema.metadata or {})
        md[b"hsv_jsbsim_attrs"] = meta.encode()
        pq.write_table(table.replace_schema_metadata(md), tmp)
        tmp.replace(p)
    return p


def load_history(path) -> pd.DataFrame:
    """Read a time history written by :func:`save_history`, ``attrs`` included."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"no time history {str(p)!r}")
    suffix = p.suffix.lower()
    if suffix == ".csv":
        df = pd.read_csv(p)
        side = p.with_name(p.name + ".json")
        if side.is_file():
            df.attrs.update(json.loads(side.read_text()))
    elif suffix == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(p)
        df = table.to_pandas()
        md = table.schema.metadata or {}
        df.attrs.clear()
        if b"hsv_jsbsim_attrs" in md:
            df.attrs.update(json.loads(md[b"hsv_jsbsim_attrs"].decode()))
    else:
        raise InputError(f"time history {str(p)!r} must end in .csv or .parquet")
    missing = [c for c in ("time_s", "beta_deg") if c not in df.columns]
    if missing:
        raise InputError(f"time history {str(p)!r} lacks columns {missing}")
    return df
