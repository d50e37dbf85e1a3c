"""The component aero database of a vehicle on the JSBSim aircraft's grid, and its checks.

:func:`build_default_components` evaluates :func:`hsv_jsbsim.aero.database.build_components` on
:data:`DEFAULT_GRID` (the grid of the committed JSBSim aircraft); :func:`check_components`
validates such a database against its vehicle and returns its arrays; :func:`channel_limits`
is the deflection range of a control channel.  The JSBSim aircraft writer, the table trims
(:mod:`hsv_jsbsim.stability.trim`) and the lateral model all read the tables through these.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.names import BODY_COEFFICIENTS, DAMPING_NAMES

__all__ = ["DEFAULT_GRID", "build_default_components", "check_components", "channel_limits", "vehicle_key"]

#: The default database grid of :func:`build_default_components` (the committed aircraft; 6.7 MB
#: per aircraft file for the default vehicle, tests keep it below 8 MB): Mach 5-25 (finer where the paper's cases
#: lie), alpha -10..20 deg (every 2.5 deg within +-5 deg), beta -10..10 deg (every 1 deg within +-2 deg, where
#: the lateral runs live), deflection -25..25 deg (every 3 deg near 0, where the SAS works; the
#: grid is clipped to the range every surface allows and that range's ends are added).
DEFAULT_GRID: dict[str, Any] = {  # the axes' breakpoints (tuples) and the altitude [m]
    "mach": (5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0),
    "alpha_deg": (-10.0, -5.0, -2.5, 0.0, 2.5, 5.0, 10.0, 15.0, 20.0),
    "beta_deg": (-10.0, -6.0, -4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 6.0, 10.0),
    "deflection_deg": (-25.0, -10.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 10.0, 25.0),
    "altitude_m": 20000.0,
}


def vehicle_key(vehicle) -> str:
    """A 16-hex-digit key of everything about ``vehicle`` that its aircraft and tables depend on
    (shape, mass properties, references, SAS settings, control surfaces): the cache key of
    the default components and of the written JSBSim aircraft."""
    mp = vehicle.mass_properties()
    h = hashlib.sha1()
    for arr in (
        vehicle.vertices_m,
        vehicle.faces,
        mp.inertia,
        mp.cg,
        [mp.mass, vehicle.s_ref_m2, vehicle.b_ref_m, vehicle.c_ref_m],
    ):
        h.update(np.ascontiguousarray(np.asarray(arr, dtype=float)).tobytes())
    h.update(json.dumps(sorted((vehicle.sas or {}).items())).encode())
    for s in vehicle.control_surfaces:
        h.update(repr((s.name, sorted(s.channels.items()), tuple(s.deflection_limits_deg))).encode())
        h.update(np.ascontiguousarray(s.vertices_m, dtype=float).tobytes())
    return h.hexdigest()[:16]


def channel_limits(vehicle, channel: str):
    """Channel range [deg] that keeps every surface it drives within its limits (None: unused)."""
    lo, hi = -math.inf, math.inf
    for s in vehicle.control_surfaces:
        g = float(s.channels.get(channel, 0.0))
        if g == 0.0:
            continue
        a, b = s.deflection_limits_deg[0] / g, s.deflection_limits_deg[1] / g
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    if not math.isfinite(lo):
        return None
    return lo, hi


def build_default_components(vehicle, grid: dict | None = None):
    """The component database of ``vehicle`` on :data:`DEFAULT_GRID` (or ``grid``).

    The deflection grid is clipped to the range that every control surface allows (as
    :func:`aerodb.build_components` requires).
    """
    g = dict(DEFAULT_GRID if grid is None else grid)
    defl = np.asarray(g["deflection_deg"], dtype=float)
    if vehicle.control_surfaces:
        lo = max(s.deflection_limits_deg[0] for s in vehicle.control_surfaces)
        hi = min(s.deflection_limits_deg[1] for s in vehicle.control_surfaces)
        inside = defl[(defl >= lo) & (defl <= hi)]
        defl = np.unique(np.concatenate([inside, [lo, hi]])) if inside.size else np.array([lo, hi])
    return aerodb.build_components(
        vehicle,
        mach=np.asarray(g["mach"], dtype=float),
        alpha_deg=np.asarray(g["alpha_deg"], dtype=float),
        beta_deg=np.asarray(g["beta_deg"], dtype=float),
        deflection_deg=defl,
        altitude_m=float(g.get("altitude_m", DEFAULT_GRID["altitude_m"])),
    )


def _axis(ds, name: str) -> np.ndarray:
    if name not in ds.coords:
        raise InputError(f"aero database has no coordinate {name!r} (from aerodb.build_components)")
    v = np.asarray(ds[name].values, dtype=float)
    if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or not np.all(np.diff(v) > 0):
        raise InputError(
            f"aero database coordinate {name!r} must hold at least 2 finite, strictly increasing "
            f"values for a JSBSim table, got {v.tolist()!r}"
        )
    return v


def check_components(vehicle, components):
    """Check that ``components`` (from :func:`aerodb.build_components`) fits ``vehicle``.

    Returns ``(axes, body, surfaces, damping)``: the breakpoints ``{"mach", "alpha", "beta",
    "deflection"}``, the body coefficient arrays ``{C: (mach, alpha, beta)}``, the surface arrays
    ``{surface: {C: (mach, alpha, beta, deflection)}}`` and the damping derivatives
    ``{name: (mach, alpha, beta)}``.  Raises InputError naming a missing or non-finite variable,
    a surface the vehicle does not have (or lacks) or reference values that disagree.
    """
    if components is None or not hasattr(components, "data_vars"):
        raise InputError(
            f"aero database must be an xarray.Dataset from aerodb.build_components, got {type(components).__name__}"
        )
    axes = {k: _axis(components, k) for k in ("mach", "alpha", "beta", "deflection")}
    if "surface" in components.coords:
        db_surfaces = [str(s) for s in np.atleast_1d(components["surface"].values)]
    else:
        db_surfaces = []
    v_surfaces = [s.name for s in vehicle.control_surfaces]
    if sorted(db_surfaces) != sorted(v_surfaces):
        raise InputError(
            f"aero database surfaces {db_surfaces} do not match vehicle {vehicle.name!r} control surfaces {v_surfaces}"
        )
    for key, attr in (("s_ref_m2", "s_ref_m2"), ("b_ref_m", "b_ref_m"), ("c_ref_m", "c_ref_m")):
        if key in components.attrs:
            a, b = float(components.attrs[key]), float(getattr(vehicle, attr))
            if not math.isclose(a, b, rel_tol=1e-9):
                raise InputError(f"aero database {key} = {a!r} differs from vehicle {vehicle.name!r}'s {b!r}")
    if "cg_m" in components.attrs:
        cg_db = np.asarray(components.attrs["cg_m"], dtype=float).ravel()
        cg_v = np.asarray(vehicle.mass_properties().cg, dtype=float)
        if cg_db.shape != (3,) or not np.allclose(cg_db, cg_v, rtol=0.0, atol=1e-9 * max(1.0, np.abs(cg_v).max())):
            raise InputError(
                f"aero database moments are about cg_m = {cg_db.tolist()} but vehicle "
                f"{vehicle.name!r}'s CG is {cg_v.tolist()}"
            )

    def get(name, dims):
        if name not in components.data_vars:
            raise InputError(f"aero database has no variable {name!r} (from aerodb.build_components)")
        da = components[name]
        if set(da.dims) != set(dims):
            raise InputError(f"aero database variable {name!r} has dims {da.dims}, expected {dims}")
        arr = np.asarray(da.transpose(*dims).values, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise InputError(f"aero database variable {name!r} holds non-finite values")
        return arr

    body = {c: get(f"body_{c}", ("mach", "alpha", "beta")) for c in BODY_COEFFICIENTS}
    surfaces: dict[str, dict[str, np.ndarray]] = {}
    for c in BODY_COEFFICIENTS if db_surfaces else ():
        arr = get(f"surface_{c}", ("surface", "mach", "alpha", "beta", "deflection"))
        for i, s in enumerate(db_surfaces):
            surfaces.setdefault(s, {})[c] = arr[i]
    damping = {d: get(d, ("mach", "alpha", "beta")) for d in DAMPING_NAMES}
    return axes, body, surfaces, damping
