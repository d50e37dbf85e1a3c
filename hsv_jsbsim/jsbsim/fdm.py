"""A loaded JSBSim FDM: loading and reuse, integrators, property nodes, initial conditions.

Measured JSBSim behaviour these rely on is in ``docs/jsbsim_facts.md``:

* **Integrators**: ``simulation/integrator/rate/rotational`` and ``position/rotational`` are set
  to Adams-Bashforth 2 (JSBSim's enum ``eIntegrateType``: 0 none, 1 rectangular Euler,
  2 trapezoidal, 3 AB2, 4 AB3, 5 AB4; FGPropagate.h).  JSBSim's default explicit Euler adds
  dt/(2 ln 10) log10/s of spurious growth; AB2 stays stable for real roots down to -1/dt.
* **Initial conditions** in JSBSim's required order: position (latitude 0, longitude 0, the
  altitude), then Mach, then alpha and beta, then heading (east, psi = 90 deg) and flight-path
  angle 0, then attitude and rates.  The pitch rate of a level flight is the rate -V/r at which
  the local horizontal turns (:func:`arc_pitch_rate`).
* JSBSim silently creates a property on write, so every property the package reads or writes
  is looked up with :func:`nodes`, which refuses missing ones.
* **Bitwise reuse**: a run's numbers depend only on its inputs, bit for bit, whether its FDM was
  loaded for it or flew other runs before (:class:`FDMPool`).  Two pieces of JSBSim state
  outlive a run: the models' own state (FCS filter and actuator histories, gear contacts, the
  auxiliary and acceleration outputs of the last frame, integrator choices, the FCS's declared
  properties), which :func:`reset_state` clears with ``reset_to_initial_conditions`` without
  running the initial condition, and JSBSim's ``FGInitialCondition``, whose property setters
  keep the wind, the airspeed direction, the Euler angles and the last-set speed/altitude/latitude
  kinds they find (the cause of the 1e-13 to 1e-9 differences of issue 16: the round-off wind of
  the previous run's initial condition survived into the next), which
  :func:`reset_initial_condition` overwrites from :data:`RESET_IC_FILE` before every
  :func:`set_initial_conditions`.  The Adams-Bashforth history is not one of them: every
  ``run_ic`` refills it from the new state (``FGPropagate::InitializeDerivatives``), and JSBSim
  does not integrate while it runs the initial condition.  ``docs/jsbsim_facts.md`` has the
  list of what was checked.
"""

from __future__ import annotations

from pathlib import Path

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import load_aircraft
from hsv_jsbsim.units import FT_M

__all__ = [
    "ADAMS_BASHFORTH_2",
    "INTEGRATOR_PROPS",
    "RESET_IC_FILE",
    "FDMPool",
    "load",
    "nodes",
    "reset_initial_condition",
    "reset_state",
    "set_integrators",
    "set_initial_conditions",
    "arc_pitch_rate",
]

#: JSBSim's enum value of Adams-Bashforth 2 (eIntegrateType: 3 = AB2, 4 = AB3, 5 = AB4), used for
#: the rotational integrators (the Adams-Bashforth family removes Euler's growth).
ADAMS_BASHFORTH_2 = 3
INTEGRATOR_PROPS = ("simulation/integrator/rate/rotational", "simulation/integrator/position/rotational")

#: The canonical initial condition (a JSBSim version-2 initialisation file shipped with the
#: package): at rest, level, heading north, on the equator at the WGS84 semimajor axis.
RESET_IC_FILE = Path(__file__).with_name("reset_ic.xml")
#: ``FGFDMExec::ResetToInitialConditions`` mode flag: re-initialise the models without running
#: the initial condition (FGFDMExec.h ``DONT_EXECUTE_RUN_IC``).
_DONT_EXECUTE_RUN_IC = 0x2
#: Altitude [ft] of the canonical initial condition (20 km; any value would do).
_RESET_ALTITUDE_FT = 20000.0 / FT_M


def load(ref):
    """A fresh FDM with the aircraft of ``ref`` (an object with ``root_dir`` and ``name``)."""
    return load_aircraft(ref.root_dir, ref.name)


#: Property-tree branches whose writable values a reused FDM gets back from its as-loaded state.
_RESTORED_BRANCHES = (
    "ic/",
    "hsv/",
    "fcs/",
    "external_reactions/",
    "simulation/",
    "aero/",
    "ap/",
    "atmosphere/wind-",
    "atmosphere/gust-",
    "atmosphere/turb-",
    "atmosphere/psiw",
)


class FDMPool:
    """Loaded JSBSim FDMs kept for reuse by later runs in the same process (one idle FDM per
    aircraft), e.g. inside a Monte Carlo worker: loading an aircraft costs about 0.2 s, a run of
    the smoke study about as much.

    ``FGFDMExec`` cannot be pickled, so a pool lives in the process that uses it.  Every FDM it
    hands out, newly loaded or reused, has been through :func:`reset_state`, and so has every FDM
    :func:`hsv_jsbsim.jsbsim.simulation.simulate` loads without a pool: a run flies bit for bit the
    same on either, whatever the FDM flew before (``tests/test_determinism.py``).  An FDM whose
    run raised is dropped, not returned.
    """

    def __init__(self):
        self._idle = {}

    @staticmethod
    def _key(ref):
        return (str(Path(ref.root_dir).resolve()), ref.name)

    @staticmethod
    def _snapshot(fdm):
        return snapshot(fdm)

    def acquire(self, ref):
        """An FDM with ``ref``'s aircraft, reset (:func:`reset_state`), and its snapshot."""
        entry = self._idle.pop(self._key(ref), None)
        if entry is None:
            fdm = load(ref)
            snap = snapshot(fdm)
        else:
            fdm, snap = entry
        reset_state(fdm, snap)
        return fdm, snap

    def release(self, ref, fdm, snapshot) -> None:
        """Keep ``fdm`` (after a run that finished) for the next run of the same aircraft."""
        self._idle[self._key(ref)] = (fdm, snapshot)


def snapshot(fdm) -> dict:
    """The writable properties under :data:`_RESTORED_BRANCHES` and their values (take it right
    after loading; :func:`reset_state` writes them back)."""
    names = []
    for line in fdm.query_property_catalog("").splitlines():
        line = line.strip()
        if line.endswith("(RW)") and line.startswith(_RESTORED_BRANCHES):
            names.append(line[: -len("(RW)")].strip())
    return {n: fdm[n] for n in names}


def reset_state(fdm, snap: dict | None = None) -> None:
    """Put a loaded FDM into the one state every run starts from, whatever it flew before.

    1. the properties of ``snap`` (:func:`snapshot` of the as-loaded FDM; None for an FDM that
       has flown nothing) get their as-loaded values back: switches, SAS gains, injected moments
       and forces, integrator settings, winds, and any property a run created by writing it;
    2. ``reset_to_initial_conditions`` without running the initial condition: every JSBSim
       model's ``InitModel`` (the FCS components' past states and the FCS's declared
       ``<property>`` values, the gear contacts, the auxiliary and acceleration outputs of the
       last frame, the atmosphere and winds, the integrators back to JSBSim's defaults), and
       simulation time 0;
    3. :func:`reset_initial_condition`.

    Running no initial condition here matters: the first frame of the next ``run_ic`` reads the
    auxiliary outputs (alpha, qbar, alphadot ...) of the frame before, which step 2 has zeroed.
    """
    for name, value in (snap or {}).items():
        fdm[name] = value
    fdm.reset_to_initial_conditions(_DONT_EXECUTE_RUN_IC)
    reset_initial_condition(fdm)


def reset_initial_condition(fdm) -> None:
    """Overwrite JSBSim's initial condition with the canonical one (:data:`RESET_IC_FILE`), so
    that the initial condition set next depends only on what is set, not on what was there.

    JSBSim's IC property setters are relative: a speed keeps the airspeed direction and the wind
    they find, alpha and beta keep the airspeed vector, an Euler angle keeps the body velocity,
    an altitude follows the kind of speed and latitude set last.  Loading the file sets the
    position, attitude, velocity (zero: no wind), body rates and Earth position angle outright;
    the writes after it fix the remaining flags (last altitude set: above sea level; last
    latitude set: geodetic) and put the position on the canonical 20 km point.  About 0.1 ms."""
    if not fdm.load_ic(str(RESET_IC_FILE), False):
        raise RuntimeError(f"JSBSim could not load its reset initial condition {RESET_IC_FILE}")
    fdm["ic/h-sl-ft"] = _RESET_ALTITUDE_FT
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    fdm["ic/h-sl-ft"] = _RESET_ALTITUDE_FT


def nodes(fdm, paths):
    """Cached property nodes; InputError naming any that does not exist."""
    pm = fdm.get_property_manager()
    missing = [p for p in paths if not pm.hasNode(p)]
    if missing:
        raise InputError(
            f"JSBSim aircraft {fdm.get_model_name()!r} lacks the properties {missing} "
            "(JSBSim would silently create them on write)"
        )
    return {p: pm.get_node(p) for p in paths}


def set_integrators(fdm) -> None:
    """Adams-Bashforth 2 for the rotational rate and attitude (module docstring)."""
    for p in INTEGRATOR_PROPS:
        fdm[p] = ADAMS_BASHFORTH_2


def set_initial_conditions(
    fdm, altitude_m, mach, alpha_deg, beta_deg, q_rad_s, *, phi_deg=0.0, p_rad_s=0.0, r_rad_s=0.0
) -> None:
    """Set JSBSim's initial conditions and run them (``run_ic``), in JSBSim's order: position
    (latitude 0, longitude 0, ``altitude_m`` [m] above sea level), Mach, alpha and beta [deg],
    heading east (psi 90 deg) and flight-path angle 0, roll angle ``phi_deg`` [deg], body rates
    p, q, r [rad/s, ECEF-relative].  Raises InputError when JSBSim refuses them.

    The result depends only on the arguments (and the loaded aircraft), not on the initial
    condition set before: :func:`reset_initial_condition` comes first."""
    reset_initial_condition(fdm)
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    fdm["ic/h-sl-ft"] = altitude_m / FT_M
    fdm["ic/mach"] = mach
    fdm["ic/alpha-deg"] = alpha_deg
    fdm["ic/beta-deg"] = beta_deg
    fdm["ic/psi-true-deg"] = 90.0
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/phi-deg"] = phi_deg
    fdm["ic/p-rad_sec"] = p_rad_s
    fdm["ic/q-rad_sec"] = q_rad_s
    fdm["ic/r-rad_sec"] = r_rad_s
    if not fdm.run_ic():
        raise InputError(f"JSBSim refused the initial condition altitude {altitude_m} m, Mach {mach}")


def arc_pitch_rate(fdm) -> float:
    """Pitch rate [rad/s, ECEF-relative] at which the local horizontal turns: -V/r (the level
    flight over the round Earth)."""
    return -fdm["velocities/vt-fps"] / fdm["position/radius-to-vehicle-ft"]
