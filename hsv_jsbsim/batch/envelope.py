"""The flight envelope a Monte Carlo study must stay inside, and the check of a study against it.

JSBSim clamps its tables at their edges, so a run outside the tables of the aircraft it flies
would silently use edge values.  Every aircraft the package flies for a vehicle is written by
:func:`hsv_jsbsim.jsbsim.aircraft.write_aircraft` on
:data:`hsv_jsbsim.jsbsim.aircraft.DEFAULT_GRID` (the committed ``aircraft/`` files included), so
the envelope is read from that grid, as data: checking a study writes and resolves no aircraft
(that happens when the runs start, in the workers, which check the aircraft they resolved
against this envelope: :func:`check_aircraft_covers`).  Altitude is bounded by the atmosphere
model (0 to :data:`hsv_jsbsim.aero.atmosphere.MAX_ALTITUDE_M`).

Nothing here imports :mod:`hsv_jsbsim.batch.study`: the study module calls these checks while it
parses (a dispersion is anything with ``kind``, ``dist`` and ``support()``).
"""

from __future__ import annotations

import math

from hsv_jsbsim.aero.atmosphere import MAX_ALTITUDE_M
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.aircraft import DEFAULT_GRID
from hsv_jsbsim.stability.growth import MIN_PERIODS_FIT

__all__ = ["flight_envelope", "check_envelope", "check_interval", "check_aircraft_covers"]

#: study input -> key of the aircraft grid (and of jsbsim.simulation.aircraft_envelope) it is
#: bounded by
_TABLE_AXES = {"mach": "mach", "alpha_deg": "alpha_deg", "beta0_deg": "beta_deg"}


def flight_envelope(vehicle: str = "htv2_like") -> dict[str, tuple[float, float]]:
    """[lo, hi] of ``altitude_m`` [m], ``mach``, ``alpha_deg`` and ``beta0_deg`` [deg] for the
    JSBSim runs of ``vehicle`` (a name or a vehicle file; the aircraft grid is the same for
    every vehicle): the ends of the aircraft's table breakpoints, and the atmosphere's range."""
    out = {"altitude_m": (0.0, float(MAX_ALTITUDE_M))}
    for name, axis in _TABLE_AXES.items():
        values = [float(v) for v in DEFAULT_GRID[axis]]
        out[name] = (min(values), max(values))
    return out


def check_interval(d, name: str, lo: float, hi: float, what: str = "") -> None:
    """InputError unless every possible sample of dispersion ``d`` lies in [lo, hi]."""
    s_lo, s_hi = d.support()
    if s_lo < lo or s_hi > hi:
        kind = {"dist": f"{d.dist} distribution", "range": "range", "list": "list", "fixed": "value"}[d.kind]
        span = f"[{s_lo:g}, {s_hi:g}]" if d.kind != "fixed" else f"{s_lo:g}"
        hint = (
            ' (a normal distribution is unbounded: use dist = "truncnorm" with low/high)' if d.dist == "normal" else ""
        )
        raise InputError(
            f"{name}: the {kind} {span} lies outside {what or 'the allowed interval'} [{lo:g}, {hi:g}]{hint}"
        )


def check_envelope(study) -> None:
    """InputError if any possible sample of ``study`` (a :class:`hsv_jsbsim.batch.study.Study`)
    lies outside :func:`flight_envelope`, or its duration holds fewer than
    :data:`hsv_jsbsim.stability.growth.MIN_PERIODS_FIT` periods of its lowest frequency."""
    vehicle = study.config["study"]["vehicle"]
    for name, (lo, hi) in flight_envelope(vehicle).items():
        check_interval(study.dispersions[name], name, lo, hi, what=f"the flight envelope of vehicle {vehicle!r}")
    dur = study.config["simulation"]["duration_s"]
    fmin = study.dispersions["freq_hz"].support()[0]
    if dur * fmin < MIN_PERIODS_FIT:
        raise InputError(
            f"[simulation] duration_s={dur:g} s holds {dur * fmin:.3g} periods of the "
            f"lowest frequency {fmin:g} Hz; k needs at least {MIN_PERIODS_FIT}"
        )


def check_aircraft_covers(tables: dict | None, vehicle: str, where: str) -> None:
    """InputError if an aircraft's table ranges ``tables`` (from
    :func:`hsv_jsbsim.jsbsim.simulation.aircraft_envelope`; None for a foreign aircraft, not
    checked) do not cover :func:`flight_envelope` (an aircraft written on another grid)."""
    if tables is None:
        return
    for name, (lo, hi) in flight_envelope(vehicle).items():
        axis = _TABLE_AXES.get(name)
        if axis is None:
            continue
        t_lo, t_hi = tables.get(axis, (-math.inf, math.inf))
        if t_lo > lo or t_hi < hi:
            raise InputError(
                f"the JSBSim aircraft {where} spans {axis} [{t_lo:g}, {t_hi:g}], "
                f"narrower than the envelope [{lo:g}, {hi:g}] studies are checked "
                f"against: delete it so that it is written again"
            )
