"""The aerodynamic database: facet-flow coefficients on a grid, as one ``xarray.Dataset``.

:func:`build` evaluates :func:`hsv_jsbsim.aero.facetflow.evaluate` over the outer product of Mach,
alpha, beta and any control-channel deflections and stores:

* ``CX CY CZ Cl Cm Cn`` (body axes, JSBSim signs, moments about the CG; Cl, Cn on
  q S_ref b_ref, Cm on q S_ref c_ref) and ``CL CD`` (wind axes), dims
  ``(mach, alpha, beta, *deflections)``;
* stability derivatives ``CY_beta Cl_beta Cn_beta CL_alpha CD_alpha Cm_alpha`` per radian and the
  same with suffix ``_per_deg``, at each grid point from the facet flow itself (not from the grid
  spacing): each facet's dCp/d(sin theta) by a central difference of its pressure law (step
  :data:`hsv_jsbsim.aero.facetflow.SIN_STEP`), times the exact d(sin theta)/d(alpha, beta) (see
  :func:`hsv_jsbsim.aero.facetflow.evaluate`, ``derivatives=True``).  This equals the central
  difference of the coefficients in alpha and beta to second order in the step (tested);
* damping derivatives ``Cl_p Cl_r Cn_p Cn_r CY_p CY_r Cm_q CZ_q CX_q`` per radian of the
  non-dimensional rates (p b/2V, q c/2V, r b/2V), dims ``(mach, alpha, beta)``, at zero control
  deflection, from the rotation-induced change of each facet's local inclination and local Mach
  number (omega x r), linearised over each facet including its own second moment of area
  (:func:`hsv_jsbsim.aero.facetflow.damping_derivatives`): the limit of central differences in the
  rates of :func:`hsv_jsbsim.aero.facetflow.evaluate` (tested against them);
* per facet (dim ``facet``, coordinate ``facet_name``: body facets, then ``<surface>+`` and
  ``<surface>-`` for the two faces of each control surface): ``cp`` and ``prms_over_qbar``
  (Laganelli / Wei & Huang Eq. 1, :func:`hsv_jsbsim.aero.laganelli.prms`).

The coefficients and p_rms/qbar are independent of altitude (perfect gas, inviscid flow:
everything is a ratio to the freestream); ``altitude_m`` is validated and recorded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from hsv_jsbsim import __version__
from hsv_jsbsim.aero import facetflow as ff
from hsv_jsbsim.aero.atmosphere import check_altitude, dynamic_pressure_Pa
from hsv_jsbsim.aero.laganelli import prms
from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.io import netcdf
from hsv_jsbsim.io.reference import PAPER_TABLES_PATH, paper_tables
from hsv_jsbsim.names import (
    BODY_COEFFICIENTS,
    CHANNELS,
    COEFFICIENTS,
    DAMPING_DERIVATIVES,
    RATE_NAMES,
    STABILITY_DERIVATIVES,
)
from hsv_jsbsim.units import RAD_PER_DEG

__all__ = [
    "COEFFICIENTS",
    "STABILITY_DERIVATIVES",
    "DAMPING_DERIVATIVES",
    "METHOD",
    "build",
    "build_components",
    "COMPONENT_COEFFICIENTS",
    "save",
    "load",
    "ensure_in_envelope",
    "paper_tables",
    "paper_rows",
    "table",
    "TABLE_COLUMNS",
    "PAPER_VEHICLES",
    "PAPER_TABLES_PATH",
]


_RATE_NAMES = RATE_NAMES

METHOD = (
    "facet-flow local inclination: weak oblique shock (windward, attached); modified Newtonian "
    "matched to the shock at detachment; Prandtl-Meyer expansion (leeward, vacuum beyond the "
    "maximum turn); base Cp = -1/M^2 (aft-facing facets); inviscid, calorically perfect gas; "
    "p_rms: Laganelli 0.006 q_e/F (Wei & Huang Eq. 1)"
)

_LONG_NAMES = {
    "CX": "axial force coefficient, body x (forward)",
    "CY": "side force coefficient, body y (right)",
    "CZ": "normal force coefficient, body z (down)",
    "Cl": "rolling moment coefficient about the CG (right wing down), on q S_ref b_ref",
    "Cm": "pitching moment coefficient about the CG (nose up), on q S_ref c_ref",
    "Cn": "yawing moment coefficient about the CG (nose right), on q S_ref b_ref",
    "CL": "lift coefficient (wind axes, up)",
    "CD": "drag coefficient (wind axes, against the velocity)",
}

# Conditions per evaluation chunk (bounds memory, about 25 MB of temporaries; one progress step
# per chunk).
_CHUNK_CONDITIONS = 16384
#: Most grid conditions (Mach x alpha x beta x deflections) one database holds: the result keeps
#: a dozen float64 values per facet and condition (about 2 GB at this size; the default grid of
#: ``hsv aero build --rudder=-20:20:10`` has 68 355).
MAX_CONDITIONS = 1_000_000


def _axis(name, values):
    arr = check_finite(name, values)
    arr = np.atleast_1d(arr).astype(float)
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D list of values, got shape {arr.shape}")
    if arr.size > 1 and np.any(np.diff(arr) <= 0):
        i = int(np.flatnonzero(np.diff(arr) <= 0)[0])
        raise InputError(f"{name} must be strictly increasing, got {arr[i]!r} then {arr[i + 1]!r}")
    return arr


def _grid(mach, alpha_deg, beta_deg, altitude_m):
    """Validated grid axes (Mach, alpha [deg], beta [deg]) and the single altitude [m] of
    :func:`build` and :func:`build_components`."""
    mach = _axis("mach", mach)
    alpha_deg = _axis("alpha_deg", alpha_deg)
    beta_deg = _axis("beta_deg", beta_deg)
    ff.check_conditions(mach, np.radians(alpha_deg), np.radians(beta_deg))
    alt = check_altitude(altitude_m)
    if alt.ndim != 0:
        raise InputError(f"altitude_m must be a single value, got shape {alt.shape}")
    return mach, alpha_deg, beta_deg, alt


def build(
    vehicle,
    mach,
    alpha_deg,
    beta_deg,
    altitude_m=20000.0,
    *,
    gamma=1.4,
    wall_temperature_ratio=1.0,
    progress=None,
    **deflections_deg,
) -> xr.Dataset:
    """Aerodynamic database of ``vehicle`` over the grid ``mach x alpha_deg x beta_deg x
    deflections`` (see the module docstring for the variables).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (:mod:`hsv_jsbsim.vehicle.geometry`).
    mach, alpha_deg, beta_deg : array_like
        Strictly increasing 1-D grids: Mach number (> 1), angle of attack and sideslip [deg]
        (|angle| < 90).
    altitude_m : float
        Geometric altitude [m], 0-86 km (recorded; the coefficients do not depend on it).
    gamma : float
        Ratio of specific heats.
    wall_temperature_ratio : float
        Tw/Te in Laganelli's p_rms factor (1: the paper's Eq. 1).
    progress : callable, optional
        ``progress(done, total)`` called after each chunk of Mach numbers.
    **deflections_deg : array_like
        Channel deflection grids [deg], keyword names among ``elevator``, ``aileron``,
        ``rudder``; each becomes a dimension in the given order.

    Raises InputError for bad input (naming the value); RuntimeError if a coefficient came out
    NaN (a bug).
    """
    mach, alpha_deg, beta_deg, alt = _grid(mach, alpha_deg, beta_deg, altitude_m)
    twr = check_finite("wall_temperature_ratio", wall_temperature_ratio)
    if twr.ndim != 0 or twr < 0:
        raise InputError(f"wall_temperature_ratio must be a single value >= 0, got {wall_temperature_ratio!r}")
    gamma = float(check_finite("gamma", gamma))
    if not gamma > 1.0:
        raise InputError(f"gamma must be > 1, got {gamma!r}")
    panels = ff.prepare(vehicle)
    channels = _channel_axes(panels, deflections_deg)
    n = mach.size * alpha_deg.size * beta_deg.size * int(np.prod([v.size for v in channels.values()] or [1]))
    if n > MAX_CONDITIONS:
        raise InputError(
            f"the grid has {n} conditions (Mach x alpha x beta x deflections), more than the {MAX_CONDITIONS} "
            "a database holds: use coarser axes"
        )
    out, n_detached = _evaluate_grid(
        panels, mach, alpha_deg, beta_deg, channels, gamma, wall_temperature_ratio, progress
    )
    dims = ("mach", "alpha", "beta", *channels)
    attrs = {
        "wall_temperature_ratio": float(wall_temperature_ratio),
        "base_cone_deg": ff.BASE_CONE_DEG,
        "sin_theta_step": ff.SIN_STEP,
        "mach_step_relative": ff.MACH_STEP,
    }
    return _dataset(
        "build",
        "database",
        panels,
        gamma,
        n_detached,
        alt,
        _data_variables(dims, out),
        _coordinates(panels, mach, alpha_deg, beta_deg, channels),
        attrs,
    )


def _channel_axes(panels, deflections_deg) -> dict[str, np.ndarray]:
    """The channel deflection grids [deg] by name, checked: known channels, strictly increasing,
    every combination within every surface's range."""
    channels = {}
    for name, values in deflections_deg.items():
        if name not in CHANNELS:
            raise InputError(f"unknown keyword {name!r}: deflection keywords are the channels {', '.join(CHANNELS)}")
        channels[name] = _axis(f"{name} deflection (deg)", values)
    if channels:
        grids = np.meshgrid(*channels.values(), indexing="ij")
        ff.surface_deflections_deg(panels, dict(zip(channels, grids, strict=True)), check=True)
    return channels


def _expand(values, axis, ndim):
    """A 1-D grid as an array of ``ndim`` dims varying along ``axis``."""
    shape = [1] * ndim
    shape[axis] = values.size
    return values.reshape(shape)


def _evaluate_grid(panels, mach, alpha_deg, beta_deg, channels, gamma, wall_temperature_ratio, progress):
    """The facet flow over the grid, in chunks of Mach numbers: name -> array (coefficients,
    stability and damping derivatives, ``cp`` and ``prms_over_qbar`` per facet) and the count of
    detached (condition, facet) pairs.

    :func:`hsv_jsbsim.aero.facetflow.evaluate_grid` solves each facet once per distinct
    condition it depends on (the body does not see the deflections); the numbers equal those of
    the code before, every facet at every condition through
    :func:`hsv_jsbsim.aero.facetflow.evaluate`, bit for bit (``tests/test_aero_fast_paths.py``
    against its copy in ``tests/aero_reference.py``)."""
    nm, na, nb = mach.size, alpha_deg.size, beta_deg.size
    grid_shape = (nm, na, nb, *(v.size for v in channels.values()))
    nfac = panels.n_facets
    chunk = max(1, _CHUNK_CONDITIONS // int(np.prod(grid_shape[1:])))
    out = {k: np.empty(grid_shape) for k in (*COEFFICIENTS, *STABILITY_DERIVATIVES)}
    out.update({k: np.empty((nm, na, nb)) for k in DAMPING_DERIVATIVES})
    out["cp"] = np.empty((*grid_shape, nfac))
    out["prms_over_qbar"] = np.empty((*grid_shape, nfac))
    n_detached = 0
    alpha_rad = np.radians(alpha_deg)
    beta_rad = np.radians(beta_deg)
    a3 = _expand(alpha_rad, 1, 3)
    b3 = _expand(beta_rad, 2, 3)
    for i0 in range(0, nm, chunk):
        sl = slice(i0, min(nm, i0 + chunk))
        base = ff.evaluate_grid(
            panels,
            mach[sl],
            alpha_rad,
            beta_rad,
            channels_deg=channels,
            gamma=gamma,
            per_facet=True,
            derivatives=True,
            check=False,
        )
        n_detached += base.n_detached
        for k in COEFFICIENTS:
            out[k][sl] = getattr(base, k)
        out["cp"][sl] = base.cp
        out["prms_over_qbar"][sl] = 2.0 * prms(base.rho_ratio, base.velocity_ratio, base.mach_e, wall_temperature_ratio)
        # stability derivatives (central differences of the facet pressure law, chain rule)
        assert base.d_dalpha is not None and base.d_dbeta is not None  # derivatives=True
        for name, (coef, angle) in STABILITY_DERIVATIVES.items():
            out[name][sl] = (base.d_dalpha if angle == "alpha" else base.d_dbeta)[coef]
        # damping derivatives at zero deflection (linearised, exact to first order in the rates)
        damp = ff.damping_derivatives(panels, _expand(mach[sl], 0, 3), a3, b3, gamma=gamma, check=False)
        for name in DAMPING_DERIVATIVES:
            out[name][sl] = damp[name]
        if progress is not None:
            progress(sl.stop, nm)
    return out, n_detached


def _coordinates(panels, mach, alpha_deg, beta_deg, channels) -> dict:
    coords = {
        "mach": ("mach", mach, {"units": "1", "long_name": "freestream Mach number"}),
        "alpha": ("alpha", alpha_deg, {"units": "deg", "long_name": "angle of attack"}),
        "beta": ("beta", beta_deg, {"units": "deg", "long_name": "angle of sideslip (positive: wind from the right)"}),
        "facet": ("facet", np.arange(panels.n_facets), {"units": "1", "long_name": "facet index"}),
        "facet_name": (
            "facet",
            panels.facet_names.astype(str),
            {"long_name": "named surface of the facet; control-surface faces are <surface>+ / <surface>-"},
        ),
    }
    for name, values in channels.items():
        coords[name] = (name, values, {"units": "deg", "long_name": f"{name} channel deflection"})
    return coords


def _data_variables(dims, out) -> dict:
    data_vars = {}
    for k in COEFFICIENTS:
        data_vars[k] = (dims, out[k], {"units": "1", "long_name": _LONG_NAMES[k]})
    for name, (coef, angle) in STABILITY_DERIVATIVES.items():
        how = f"d{coef}/d{angle} from each facet's pressure law (central difference in sin theta, chain rule)"
        data_vars[name] = (dims, out[name], {"units": "1/rad", "long_name": how})
        data_vars[f"{name}_per_deg"] = (dims, out[name] * RAD_PER_DEG, {"units": "1/deg", "long_name": how})
    for name, (coef, idx) in DAMPING_DERIVATIVES.items():
        data_vars[name] = (
            ("mach", "alpha", "beta"),
            out[name],
            {"units": "1/rad", "long_name": f"d{coef}/d({_RATE_NAMES[idx]}) at zero deflection, linearised facet flow"},
        )
    fdims = (*dims, "facet")
    data_vars["cp"] = (fdims, out["cp"], {"units": "1", "long_name": "pressure coefficient (p_e - p_inf)/q_inf"})
    data_vars["prms_over_qbar"] = (
        fdims,
        out["prms_over_qbar"],
        {"units": "1", "long_name": "rms pressure fluctuation / freestream dynamic pressure"},
    )
    return data_vars


def _dataset(function, what, panels, gamma, n_detached, altitude_m, data_vars, coords, extra_attrs):
    """The Dataset of :func:`build` / :func:`build_components` with their common attrs; a NaN
    anywhere is a bug of the facet-flow model and raises RuntimeError naming the variable."""
    attrs = {
        "title": f"facet-flow aerodynamic {what} of {panels.vehicle_name}",
        "vehicle": panels.vehicle_name,
        "gamma": float(gamma),
        "method": METHOD,
        "n_detached": int(n_detached),
        "s_ref_m2": panels.s_ref_m2,
        "b_ref_m": panels.b_ref_m,
        "c_ref_m": panels.c_ref_m,
        "cg_m": [float(x) for x in panels.cg_m],
        "altitude_m": float(altitude_m),
        **extra_attrs,
        "axes": "body axes x forward, y right, z down; JSBSim signs; moments about the CG",
        "hsv_jsbsim_version": __version__,
    }
    ds = xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)
    for name, var in ds.data_vars.items():
        if np.isnan(var.values).any():
            raise RuntimeError(f"aerodb.{function} produced NaN in {name} (a bug in the facet-flow model)")
    return ds


def save(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to NetCDF-4 (``path``); :func:`load` gives back an identical Dataset.

    InputError if the folder does not exist; the file appears only when complete
    (:func:`hsv_jsbsim.io.netcdf.write_netcdf`)."""
    return netcdf.write_netcdf(ds, path)


def load(path) -> xr.Dataset:
    """Read a database written by :func:`save` (into memory; the file is closed)."""
    return netcdf.read_netcdf(path, what="aero database")


def ensure_in_envelope(ds: xr.Dataset, **values):
    """Raise InputError if a value lies outside the database's grid.

    Keywords: ``mach``, ``alpha_deg``, ``beta_deg`` and channel names (``rudder`` ...), scalars or
    arrays."""
    for key, value in values.items():
        if value is None:
            continue
        dim = {"alpha_deg": "alpha", "beta_deg": "beta"}.get(key, key)
        if dim not in ds.dims:
            raise InputError(f"the database has no dimension for {key!r}; it has {list(ds.dims)}")
        v = check_finite(key, value)
        lo, hi = float(ds[dim].min()), float(ds[dim].max())
        bad = (v < lo) | (v > hi)
        if np.any(bad):
            raise InputError(f"{key} = {float(v[bad].ravel()[0])!r} is outside the database range [{lo}, {hi}]")


#: Columns of :func:`table` (and of ``hsv aero table --csv``), the layout of the paper's Table 1.
TABLE_COLUMNS = ("beta_deg", "Cx", "Cy", "Cz", "Cl", "Cm", "Cn", "L_Nm", "N_Nm")
#: Vehicles for which the paper's Tables 1 and 2 stand beside ours (same body, same rudders).
PAPER_VEHICLES = ("htv2_like", "htv2_paper_inertia")


def table(vehicle, mach, altitude_m, alpha_deg, beta_deg, channels_deg=None):
    """Table-1 layout for ``vehicle``: one row per beta [deg] with Cx ... Cn and the dimensional
    rolling and yawing moments L = Cl q S b, N = Cn q S b [N m] (JSBSim signs)."""
    beta_deg = np.atleast_1d(np.asarray(beta_deg, dtype=float))
    res = ff.evaluate(vehicle, mach, np.radians(alpha_deg), np.radians(beta_deg), channels_deg=channels_deg)
    qbar = float(dynamic_pressure_Pa(altitude_m, mach))
    qsb = qbar * vehicle.s_ref_m2 * vehicle.b_ref_m
    return pd.DataFrame(
        {
            "beta_deg": beta_deg,
            "Cx": res.CX,
            "Cy": res.CY,
            "Cz": res.CZ,
            "Cl": res.Cl,
            "Cm": res.Cm,
            "Cn": res.Cn,
            "L_Nm": res.Cl * qsb,
            "N_Nm": res.Cn * qsb,
        }
    )


def paper_rows(vehicle_name, mach, altitude_m, alpha_deg, beta_deg):
    """The paper's Table 1/2 rows in JSBSim signs (its row at -beta) for each beta, or None where
    the paper has no row (other vehicle, Mach, alpha, altitude or beta)."""
    out = [None] * len(beta_deg)
    if vehicle_name not in PAPER_VEHICLES or mach != 10.0 or alpha_deg != 0.0:
        return out
    tab = paper_tables()
    tab = tab[np.isclose(tab["altitude_m"], altitude_m)]
    if tab.empty:
        return out
    tab = tab.set_index("beta_deg")
    for i, b in enumerate(beta_deg):
        if -b in tab.index:
            out[i] = tab.loc[-b]
    return out


#: Coefficients stored per part by :func:`build_components`.
COMPONENT_COEFFICIENTS = BODY_COEFFICIENTS


def _part_coefficients(res, mask, panels):
    """Body-axis coefficients of the facets selected by ``mask`` from a per-facet evaluation:
    the pressure force -(p_e - p_inf) A n on each facet and its moment about the CG."""
    force = -(res.cp * res.areas_m2)[..., mask, None] * res.normals[..., mask, :]
    moment = np.cross(res.arms_m[..., mask, :], force)
    f = force.sum(axis=-2) / panels.s_ref_m2
    m = moment.sum(axis=-2) / panels.s_ref_m2
    return {
        "CX": f[..., 0],
        "CY": f[..., 1],
        "CZ": f[..., 2],
        "Cl": m[..., 0] / panels.b_ref_m,
        "Cm": m[..., 1] / panels.c_ref_m,
        "Cn": m[..., 2] / panels.b_ref_m,
    }


def build_components(
    vehicle, mach, alpha_deg, beta_deg, deflection_deg, altitude_m=20000.0, *, gamma=1.4, progress=None
) -> xr.Dataset:
    """The database split by part, for simulators that mix the control channels themselves.

    Facet forces are additive and each control surface's force depends only on its own
    deflection (no shielding in facet-flow theory), so the coefficients of the whole vehicle at
    any channel setting are ``body_C(mach, alpha, beta) + sum_s surface_C(s, mach, alpha, beta,
    delta_s)`` with ``delta_s = sum_c gain_sc * channel_c`` (``ControlSurface.channels``); a test
    checks this against :func:`build`.

    Returns a Dataset with ``body_CX ... body_Cn`` over (mach, alpha, beta), ``surface_CX ...
    surface_Cn`` over (surface, mach, alpha, beta, deflection) where ``deflection`` [deg] is the
    surface's own deflection, the damping derivatives over (mach, alpha, beta) (zero deflection,
    as in :func:`build`), and per-surface coordinates ``deflection_min_deg``/``deflection_max_deg``
    and channel gains ``gain_<channel>``. ``deflection_deg`` must lie inside every surface's
    limits (InputError naming the value otherwise).
    """
    mach, alpha_deg, beta_deg, alt = _grid(mach, alpha_deg, beta_deg, altitude_m)
    delta = _axis("deflection_deg", deflection_deg)
    panels = ff.prepare(vehicle)
    surfaces = panels.surfaces
    for s in surfaces:
        lo, hi = s.deflection_limits_deg
        bad = (delta < lo) | (delta > hi)
        if np.any(bad):
            raise InputError(
                f"deflection_deg = {float(delta[bad][0])!r} is outside the limits [{lo}, {hi}] deg "
                f"of control surface {s.name!r}"
            )
    nm, na, nb, nd = mach.size, alpha_deg.size, beta_deg.size, delta.size
    m3 = mach[:, None, None]
    a3 = np.radians(alpha_deg)[None, :, None]
    b3 = np.radians(beta_deg)[None, None, :]
    names = panels.facet_names.astype(str)
    body_mask = np.zeros(len(names), dtype=bool)
    body_mask[: panels.normals.shape[0]] = True

    res = ff.evaluate(panels, m3, a3, b3, gamma=gamma, per_facet=True, check=False)
    body = _part_coefficients(res, body_mask, panels)
    n_detached = int(res.n_detached)
    surf = {k: np.empty((len(surfaces), nm, na, nb, nd)) for k in COMPONENT_COEFFICIENTS}
    m4, a4, b4 = m3[..., None], a3[..., None], b3[..., None]
    d4 = delta[None, None, None, :]
    for i, s in enumerate(surfaces):
        # drive this surface to each deflection through one of its channels; the other
        # surfaces' faces are not used, so their (possibly out-of-range) setting is irrelevant
        channel, gain = next((c, g) for c, g in s.channels.items() if g != 0.0)
        res_s = ff.evaluate(
            panels, m4, a4, b4, channels_deg={channel: d4 / gain}, gamma=gamma, per_facet=True, check=False
        )
        mask = np.isin(names, [f"{s.name}+", f"{s.name}-"])
        part = _part_coefficients(res_s, mask, panels)
        for k in COMPONENT_COEFFICIENTS:
            surf[k][i] = np.broadcast_to(part[k], (nm, na, nb, nd))
        if progress is not None:
            progress(i + 1, len(surfaces))
    damp = ff.damping_derivatives(panels, m3, a3, b3, gamma=gamma, check=False)

    coords = {
        "mach": ("mach", mach, {"units": "1", "long_name": "freestream Mach number"}),
        "alpha": ("alpha", alpha_deg, {"units": "deg", "long_name": "angle of attack"}),
        "beta": ("beta", beta_deg, {"units": "deg", "long_name": "angle of sideslip (positive: wind from the right)"}),
        "deflection": (
            "deflection",
            delta,
            {"units": "deg", "long_name": "control-surface deflection (right-hand rotation about its hinge axis)"},
        ),
        "surface": ("surface", np.array([s.name for s in surfaces], dtype=str), {"long_name": "control surface"}),
        "deflection_min_deg": (
            "surface",
            np.array([s.deflection_limits_deg[0] for s in surfaces], float),
            {"units": "deg"},
        ),
        "deflection_max_deg": (
            "surface",
            np.array([s.deflection_limits_deg[1] for s in surfaces], float),
            {"units": "deg"},
        ),
    }
    for c in ff.CHANNELS:
        coords[f"gain_{c}"] = (
            "surface",
            np.array([float(s.channels.get(c, 0.0)) for s in surfaces]),
            {"units": "deg/deg", "long_name": f"surface deflection per degree of {c}"},
        )
    data_vars: dict[str, tuple] = {}
    for k in COMPONENT_COEFFICIENTS:
        data_vars[f"body_{k}"] = (
            ("mach", "alpha", "beta"),
            np.broadcast_to(body[k], (nm, na, nb)).copy(),
            {"units": "1", "long_name": _LONG_NAMES[k] + ", closed body alone"},
        )
        data_vars[f"surface_{k}"] = (
            ("surface", "mach", "alpha", "beta", "deflection"),
            surf[k],
            {"units": "1", "long_name": _LONG_NAMES[k] + ", one control surface alone"},
        )
    for name, (coef, idx) in DAMPING_DERIVATIVES.items():
        data_vars[name] = (
            ("mach", "alpha", "beta"),
            np.broadcast_to(damp[name], (nm, na, nb)).copy(),
            {"units": "1/rad", "long_name": f"d{coef}/d({_RATE_NAMES[idx]}) at zero deflection"},
        )
    return _dataset("build_components", "components", panels, gamma, n_detached, alt, data_vars, coords, {})
