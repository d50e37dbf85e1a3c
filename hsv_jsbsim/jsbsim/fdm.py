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
"""

from __future__ import annotations

from pathlib import Path

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import load_aircraft
from hsv_jsbsim.units import FT_M

__all__ = [
    "ADAMS_BASHFORTH_2",
    "INTEGRATOR_PROPS",
    "FDMPool",
    "load",
    "nodes",
    "set_integrators",
    "set_initial_conditions",
    "arc_pitch_rate",
]

#: JSBSim's enum value of Adams-Bashforth 2 (eIntegrateType: 3 = AB2, 4 = AB3, 5 = AB4), used for
#: the rotational integrators (the Adams-Bashforth family removes Euler's growth).
ADAMS_BASHFORTH_2 = 3
INTEGRATOR_PROPS = ("simulation/integrator/rate/rotational", "simulation/integrator/position/rotational")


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
    def _key(ref):
        return (str(Path(ref.root_dir).resolve()), ref.name)

    @staticmethod
    def _snapshot(fdm):
        names = []
        for line in fdm.query_property_catalog("").splitlines():
            line = line.strip()
            if line.endswith("(RW)") and line.startswith(_RESTORED_BRANCHES):
                names.append(line[: -len("(RW)")].strip())
        return {n: fdm[n] for n in names}

    def acquire(self, ref):
        """An FDM with ``ref``'s aircraft in its as-loaded state, and its snapshot."""
        entry = self._idle.pop(self._key(ref), None)
        if entry is None:
            fdm = load(ref)
            return fdm, self._snapshot(fdm)
        fdm, snapshot = entry
        for name, value in snapshot.items():
            fdm[name] = value
        fdm.reset_to_initial_conditions(0)  # the state of the as-loaded initial conditions
        return fdm, snapshot

    def release(self, ref, fdm, snapshot) -> None:
        """Keep ``fdm`` (after a run that finished) for the next run of the same aircraft."""
        self._idle[self._key(ref)] = (fdm, snapshot)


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
    p, q, r [rad/s, ECEF-relative].  Raises InputError when JSBSim refuses them."""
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
