"""Fin design to target stability derivatives: fit fin geometry to N_beta, L_beta, Cn_beta,
Cl_beta or Cm_alpha at given flight conditions, on the facet-flow model.

:func:`fit_fins` moves the chosen parameters of the chosen fins (root leading edge x, y, z,
cant, span, root and tip chord, leading-edge sweep; :data:`hsv_jsbsim.vehicle.fins.FIN_PARAMETERS`)
within box bounds, keeps a mirrored fin the mirror image of its partner, keeps a root on a named
body surface if asked, limits the trailing edges' overhang behind the base, and minimises the
targets' residuals with ``scipy.optimize.least_squares`` (trust-region reflective, box bounds).
Each candidate is one call of :func:`hsv_jsbsim.prms.levels.mathieu_coefficients` over every
lateral target condition at once (N_beta0, L_beta0 [N m/rad], Cn_beta, Cl_beta [1/rad]: the
same numbers ``hsv aero mathieu`` prints) and, for Cm_alpha targets, one call of
:func:`hsv_jsbsim.aero.facetflow.evaluate` with ``derivatives=True``.

Residuals (dimensionless, what is squared and summed):

* an equality target ``value``: ``weight (q - value) / |value|`` (a relative error);
* a bound target ``minimum`` (or ``maximum``) over its conditions:
  ``weight max(0, minimum - q) / scale`` per condition, ``scale`` in the quantity's units;
* the overhang limit: ``max(0, overhang - max_overhang_m) / OVERHANG_PENALTY_M``, a stiff
  penalty (1 mm over the limit costs as much as a 100 % miss), since least_squares takes only
  box bounds; the result reports the overhang reached.

An equality target is *met* when ``|q - value| <= tolerance_pct`` % of ``|value|``; a bound target
when no condition is more than ``tolerance`` (quantity units, default ``0.05 scale``) beyond it.
If a target is not met after the fit, :func:`fit_fins` still returns the best fit, with every
residual, and warns with :class:`UnreachableTargetWarning`.  Bounds that cannot describe a valid
layout (lo >= hi, a root off the body, two fins whose roots may overlap, a mirrored fin with its
own bounds, an unknown fin or parameter) raise :class:`InputError` naming the bound.

Why this module sits in ``stability``: the fit needs the facet-flow derivatives and the Mathieu
breakdown of :mod:`hsv_jsbsim.prms.levels` (the prms layer), so it cannot live in ``vehicle``
(below ``aero``); it is a static-stability design tool, the sibling of :mod:`hsv_jsbsim.stability.sas`
(the SAS design), and ``stability`` is the layer directly above ``prms``.  The geometry half
(parameters from and to a fin, placement on the body, the vehicle file) is
:mod:`hsv_jsbsim.vehicle.fins`.

The targets file read by :func:`load_fit_spec` (``hsv vehicle fit TARGETS.toml``), see
``data/vehicles/targets/paper_tables.toml`` for a commented example::

    base_vehicle = "htv2_like"        # shipped name, or a path relative to this file
    name = "..."; description = "..." # of the fitted vehicle
    max_overhang_m = 1.5              # optional limit on any trailing edge behind the base [m]
    tradeoff_overhangs_m = [...]      # optional Pareto sweep over that limit
    [[target]] quantity = "N_beta" | "L_beta" (N m/deg) | "Cn_beta" | "Cl_beta" | "Cm_alpha" (1/rad)
               mach, altitude_m, alpha_deg (numbers or equal-length arrays, broadcast)
               value = ... | minimum = ... | maximum = ...;  weight, tolerance_pct, scale, tolerance, label
    [[fin]]    name = "..."; root_on = "ABC" (optional); mirrored_by = "..." (optional)
               bounds = { span_m = [lo, hi], ... }   (the free parameters)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from hsv_jsbsim.aero import facetflow
from hsv_jsbsim.aero.atmosphere import check_altitude
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.toml import Table, read_toml
from hsv_jsbsim.prms.levels import mathieu_coefficients
from hsv_jsbsim.stability.fin_batch import FIN_COLUMNS, TargetFlow, fin_plates, stack_conditions
from hsv_jsbsim.units import RAD_PER_DEG
from hsv_jsbsim.vehicle import fins as fingeo
from hsv_jsbsim.vehicle.geometry import Vehicle, load_vehicle

__all__ = [
    "QUANTITIES",
    "OVERHANG_PENALTY_M",
    "UnreachableTargetWarning",
    "Target",
    "FitSpec",
    "FinFit",
    "derivatives",
    "fit_fins",
    "overhang_tradeoff",
    "load_fit_spec",
]

#: Target quantities and their units.
QUANTITIES = {"N_beta": "N m/deg", "L_beta": "N m/deg", "Cn_beta": "1/rad", "Cl_beta": "1/rad", "Cm_alpha": "1/rad"}
_LATERAL = ("N_beta", "L_beta", "Cn_beta", "Cl_beta")

#: Overhang beyond the limit that costs a residual of 1 [m] (module docstring).
OVERHANG_PENALTY_M = 1e-3

#: Geometric validity limits a bound may not cross (those of ``ControlSurface.fin``).
_HARD_LIMITS = {
    "cant_deg": (-89.0, 89.0),
    "le_sweep_deg": (-89.0, 89.0),
    "span_m": (0.0, np.inf),
    "root_chord_m": (0.0, np.inf),
    "tip_chord_m": (0.0, np.inf),
}  # open, but tip_chord_m may be 0


class UnreachableTargetWarning(UserWarning):
    """A fin fit ended with targets not met within the bounds (the best fit is returned)."""


@dataclass(frozen=True)
class Target:
    """One target: ``quantity`` (a key of :data:`QUANTITIES`, in those units) at the conditions
    ``mach``, ``altitude_m`` [m], ``alpha_deg`` [deg] (broadcast to 1-D arrays).  Exactly one of
    ``value`` (equality), ``minimum`` or ``maximum`` (a bound at every condition)."""

    quantity: str
    mach: object
    altitude_m: object = 20000.0
    alpha_deg: object = 0.0
    value: float | None = None
    minimum: float | None = None
    maximum: float | None = None
    weight: float = 1.0
    tolerance_pct: float = 5.0
    scale: float | None = None
    tolerance: float | None = None
    label: str = ""

    def __post_init__(self):
        if self.quantity not in QUANTITIES:
            raise InputError(f"target quantity {self.quantity!r} is not one of {', '.join(QUANTITIES)}")
        given = [k for k in ("value", "minimum", "maximum") if getattr(self, k) is not None]
        if len(given) != 1:
            raise InputError(
                f"target {self.quantity}: give exactly one of value, minimum, maximum (got {given or 'none'})"
            )
        try:
            m, h, a = np.broadcast_arrays(
                *(
                    np.atleast_1d(np.asarray(x, dtype=float)).ravel()
                    for x in (self.mach, self.altitude_m, self.alpha_deg)
                )
            )
        except ValueError:
            raise InputError(
                f"target {self.quantity}: mach, altitude_m and alpha_deg must be numbers or arrays of one common length"
            ) from None
        if not np.all(np.isfinite(m) & (m > 1.0)):
            raise InputError(f"target {self.quantity}: mach must be finite and > 1, got {m.tolist()}")
        check_altitude(h)
        if not np.all(np.isfinite(a)):
            raise InputError(f"target {self.quantity}: alpha_deg must be finite")
        if self.value is not None and self.value == 0:
            raise InputError(f"target {self.quantity}: value = 0 has no relative error; give a minimum/maximum instead")
        if not self.weight > 0 or not self.tolerance_pct > 0:
            raise InputError(f"target {self.quantity}: weight and tolerance_pct must be > 0")
        if self.scale is not None and not self.scale > 0:
            raise InputError(f"target {self.quantity}: scale must be > 0, got {self.scale!r}")
        object.__setattr__(self, "mach", m.copy())
        object.__setattr__(self, "altitude_m", h.copy())
        object.__setattr__(self, "alpha_deg", a.copy())
        if not self.label:
            object.__setattr__(self, "label", self._default_label())

    def _default_label(self) -> str:
        bits = [self.quantity]
        for name, arr, unit in (
            ("M", self.mach, ""),
            ("h", np.asarray(self.altitude_m) / 1000.0, " km"),
            ("alpha", self.alpha_deg, " deg"),
        ):
            u = np.unique(np.asarray(arr))
            bits.append(f"{name} {u[0]:g}{unit}" if u.size == 1 else f"{name} {u.min():g}..{u.max():g}{unit}")
        return " ".join(bits)

    @property
    def kind(self) -> str:
        return "value" if self.value is not None else ("minimum" if self.minimum is not None else "maximum")

    @property
    def goal(self) -> float:
        goal = self.value if self.value is not None else (self.minimum if self.minimum is not None else self.maximum)
        assert goal is not None  # exactly one is given (__post_init__)
        return float(goal)

    @property
    def residual_scale(self) -> float:
        """What one unit of residual is, in the quantity's units."""
        if self.value is not None:
            return abs(float(self.value))
        if self.scale is not None:
            return float(self.scale)
        return max(abs(self.goal), 0.01 if self.quantity.startswith("C") else 1.0)

    def residuals(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self.value is not None:
            return self.weight * (q - self.value) / abs(self.value)
        if self.minimum is not None:
            return self.weight * np.maximum(0.0, self.minimum - q) / self.residual_scale
        return self.weight * np.maximum(0.0, q - self.maximum) / self.residual_scale

    def met(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self.value is not None:
            return np.abs(q - self.value) <= self.tolerance_pct / 100.0 * abs(self.value)
        tol = 0.05 * self.residual_scale if self.tolerance is None else float(self.tolerance)
        if self.minimum is not None:
            return q >= self.minimum - tol
        assert self.maximum is not None  # exactly one is given (__post_init__)
        return q <= self.maximum + tol


# --------------------------------------------------------------------------------------
# the derivatives, vectorised over all targets' conditions


def derivatives(vehicle, targets) -> list[np.ndarray]:
    """Each target's quantity at its conditions (a list of 1-D arrays, units of :data:`QUANTITIES`):
    one :func:`mathieu_coefficients` call for all lateral targets, one facet-flow call for all
    Cm_alpha targets."""
    targets = list(targets)
    lat, lon, where = stack_conditions(targets)
    values: dict[str, np.ndarray] = {}
    if lat[0].size:
        mc = mathieu_coefficients(vehicle, lat[0], lat[1], lat[2])
        values.update(
            N_beta=np.asarray(mc.N_beta0) * RAD_PER_DEG,
            L_beta=np.asarray(mc.L_beta0) * RAD_PER_DEG,
            Cn_beta=np.asarray(mc.Cn_beta),
            Cl_beta=np.asarray(mc.Cl_beta),
        )
    if lon[0].size:
        res = facetflow.evaluate(vehicle, lon[0], np.radians(lon[2]), 0.0, derivatives=True)
        assert res.d_dalpha is not None  # derivatives=True
        values["Cm_alpha"] = np.asarray(res.d_dalpha["Cm"])
    return [values[t.quantity][sl] for t, (_, sl) in zip(targets, where, strict=True)]


# --------------------------------------------------------------------------------------
# the fit


@dataclass
class FinFit:
    """The result of :func:`fit_fins`.

    vehicle: the fitted vehicle (the base with its fins replaced; same mass properties);
    parameters: fin name -> :class:`hsv_jsbsim.vehicle.fins.FinParameters` of every fin the fit
    moved (mirrors included); initial_parameters: the same before the fit; residuals: one row per
    (target, condition) (label, quantity, unit, kind, mach, altitude_m, alpha_deg, goal, value,
    error_pct (equality targets: 100 (value - goal)/goal), met); active_bounds: text per bound
    at which the fit stopped; overhang_m: largest trailing-edge overhang behind the base [m] of
    any control surface; overhang_by_surface_m; max_overhang_m: the limit (None: none); met: every
    target met; cost: 0.5 sum of squared residuals; success, message, nfev: from least_squares.
    """

    vehicle: Vehicle
    parameters: dict
    initial_parameters: dict
    residuals: pd.DataFrame
    active_bounds: list
    overhang_m: float
    overhang_by_surface_m: dict
    max_overhang_m: float | None
    met: bool
    cost: float
    success: bool
    message: str
    nfev: int
    free: list = field(default_factory=list)

    def summary(self) -> str:
        """Fitted parameters, residuals and active bounds as text (what ``hsv vehicle fit`` prints)."""
        lines = ["fitted fin parameters (initial -> fitted):"]
        for name, p in self.parameters.items():
            p0 = self.initial_parameters[name]
            moved = [
                f"{k} {getattr(p0, k):.4g} -> {getattr(p, k):.4g}"
                for k in fingeo.FIN_PARAMETERS
                if abs(getattr(p, k) - getattr(p0, k)) > 1e-9
            ]
            lines.append(f"  {name}: " + ("; ".join(moved) if moved else "unchanged"))
        lines.append(
            f"overhang behind the base: {self.overhang_m:.3f} m"
            + ("" if self.max_overhang_m is None else f" (limit {self.max_overhang_m:.3f} m)")
        )
        lines.append("residuals:")
        for r in self.residuals.itertuples(index=False):
            err = f"{r.error_pct:+.2f} %" if np.isfinite(r.error_pct) else f"{r.kind} {r.goal:g}"
            lines.append(
                f"  {r.label:<40s} at M {r.mach:g}, h {r.altitude_m / 1000:g} km, alpha {r.alpha_deg:g}: "
                f"{r.value:.5g} {r.unit} (goal {r.goal:g}; {err}){'' if r.met else '  NOT MET'}"
            )
        lines.append("active bounds: " + (", ".join(self.active_bounds) if self.active_bounds else "none"))
        lines.append(
            f"targets met: {'yes' if self.met else 'NO'}  "
            f"(cost {self.cost:.4g}, {self.nfev} evaluations; {self.message})"
        )
        return "\n".join(lines)


@dataclass(frozen=True)
class _Free:
    fin: str
    param: str
    lo: float
    hi: float


class _Problem:
    """The bounds checked, the free parameters in order, and the map from them to a vehicle."""

    def __init__(self, vehicle, bounds, mirror, root_on, max_overhang_m):
        self.vehicle = vehicle
        self.base_x = fingeo.base_x_m(vehicle)
        self.max_overhang_m = None if max_overhang_m is None else float(max_overhang_m)
        if self.max_overhang_m is not None and not np.isfinite(self.max_overhang_m):
            raise InputError(f"max_overhang_m must be finite, got {max_overhang_m!r}")
        surfaces = {c.name: c for c in vehicle.control_surfaces}
        self.templates = surfaces
        self.params0 = {}
        mirror = dict(mirror or {})  # follower -> leader
        root_on = dict(root_on or {})
        bounds = {str(k): dict(v) for k, v in dict(bounds).items()}
        if not bounds:
            raise InputError("bounds: give at least one fin with at least one free parameter")
        for name in list(bounds) + list(mirror) + list(mirror.values()) + list(root_on):
            if name not in surfaces:
                raise InputError(
                    f"bounds: vehicle {vehicle.name!r} has no control surface {name!r}; it has {list(surfaces)}"
                )
        for name in set(bounds) | set(mirror) | set(mirror.values()):
            p = fingeo.fin_parameters(surfaces[name])
            if p is None:
                raise InputError(
                    f"bounds: control surface {name!r} is not a trapezoidal fin "
                    '(shape = "fin"); only fins can be fitted'
                )
            self.params0[name] = p
        for follower, leader in mirror.items():
            if follower in bounds:
                raise InputError(
                    f"bounds: fin {follower!r} is the mirror of {leader!r}; give bounds on {leader!r} only"
                )
            if leader in mirror:
                raise InputError(
                    f"bounds: mirror chain {follower!r} -> {leader!r} -> {mirror[leader]!r}; "
                    "mirror a fin that moves itself"
                )
            if leader not in bounds:
                raise InputError(f"bounds: fin {follower!r} mirrors {leader!r}, which has no bounds (nothing moves)")
        self.mirror = mirror
        self.root_on = root_on
        self.free = []
        for name, tab in bounds.items():
            if not tab:
                raise InputError(f"bounds[{name!r}]: no free parameter")
            for param, lohi in tab.items():
                where = f"bounds[{name!r}][{param!r}]"
                if param not in fingeo.FIN_PARAMETERS:
                    raise InputError(
                        f"{where}: unknown fin parameter; fin parameters are {', '.join(fingeo.FIN_PARAMETERS)}"
                    )
                try:
                    lo, hi = (float(x) for x in lohi)
                except (TypeError, ValueError):
                    raise InputError(f"{where} must be [lo, hi], got {lohi!r}") from None
                if not (np.isfinite(lo) and np.isfinite(hi)):
                    raise InputError(f"{where} must be finite, got [{lo}, {hi}]")
                if not lo < hi:
                    raise InputError(
                        f"{where}: lo must be < hi, got [{lo}, {hi}] (leave a parameter out to keep it fixed)"
                    )
                hard = _HARD_LIMITS.get(param)
                if hard is not None:
                    low_ok = lo >= hard[0] if param == "tip_chord_m" else lo > hard[0]
                    if not (low_ok and hi < hard[1]):
                        valid = {"cant_deg": "(-89, 89)", "le_sweep_deg": "(-89, 89)", "tip_chord_m": ">= 0"}.get(
                            param, "> 0"
                        )
                        raise InputError(f"{where}: [{lo}, {hi}] leaves the valid range of a fin, {valid}")
                if param == "z_m" and name in root_on:
                    raise InputError(
                        f"{where}: the root of {name!r} is kept on body surface {root_on[name]!r}, "
                        "which sets z_m; do not give z_m bounds too"
                    )
                self.free.append(_Free(name, param, lo, hi))
        self.lo = np.array([f.lo for f in self.free])
        self.hi = np.array([f.hi for f in self.free])
        self._check_placement()

    # -- parameters <-> vehicle ------------------------------------------------------------

    def fin_params(self, theta) -> dict:
        vals: dict[str, dict] = {name: {} for name in self.params0}
        for f, x in zip(self.free, theta, strict=True):
            vals[f.fin][f.param] = x
        out = {}
        for name, p in self.params0.items():
            if name in self.mirror:
                continue
            q = p.with_values(**vals[name])
            if name in self.root_on:
                q = q.with_values(z_m=fingeo.root_contact_z_m(self.vehicle, self.root_on[name], q))
            out[name] = q
        for follower, leader in self.mirror.items():
            hinge = self.params0[follower].hinge_chord_fraction
            out[follower] = replace(fingeo.mirror_parameters(out[leader]), hinge_chord_fraction=hinge)
        return out

    def fin_columns(self, thetas) -> dict:
        """:meth:`fin_params` of the S parameter sets ``thetas`` (S, n) at once: fin name ->
        {parameter: (S,) array} (the columns of :func:`hsv_jsbsim.stability.fin_batch.fin_plates`),
        the same numbers."""
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        n = thetas.shape[0]
        out = {}
        for name, p in self.params0.items():
            if name in self.mirror:
                continue
            cols = {k: np.full(n, float(getattr(p, k))) for k in FIN_COLUMNS}
            for j, f in enumerate(self.free):
                if f.fin == name:
                    cols[f.param] = thetas[:, j].copy()
            if name in self.root_on:
                # root_contact_z_m: the plane's largest z over the leading edge and the aft end
                # of the root chord under the body (its trailing edge or the base)
                x_le = cols["x_m"]
                x_aft = np.maximum(x_le - cols["root_chord_m"], self.base_x)
                xs = np.stack([x_le, np.minimum(x_aft, x_le)], axis=1)
                z = fingeo.surface_plane_z_m(self.vehicle, self.root_on[name], xs, cols["y_m"][:, None])
                cols["z_m"] = np.max(z, axis=1)
            out[name] = cols
        for follower, leader in self.mirror.items():
            cols = dict(out[leader])
            cols["y_m"], cols["cant_deg"] = -cols["y_m"], -cols["cant_deg"]
            cols["hinge_chord_fraction"] = np.full(n, float(self.params0[follower].hinge_chord_fraction))
            out[follower] = cols
        return out

    def surfaces(self, params) -> list:
        return [fingeo.build_fin(c, params[c.name]) if c.name in params else c for c in self.vehicle.control_surfaces]

    def candidate(self, theta):
        params = self.fin_params(theta)
        return fingeo.with_control_surfaces(self.vehicle, self.surfaces(params)), params

    def overhangs(self, vehicle) -> dict:
        return {c.name: fingeo.overhang_m(vehicle, c) for c in vehicle.control_surfaces}

    def residual_function(self, targets, flows=None):
        """``residuals(thetas)``: the residuals (S, m) of the S parameter sets ``thetas`` (S, n)
        (rows of :meth:`residuals_of` for each, the same numbers), in one batched facet-flow
        call of :class:`hsv_jsbsim.stability.fin_batch.TargetFlow`.  ``flows``: a dict that
        keeps the TargetFlow by the moving fins' names for the next fit of the same vehicle
        and targets (:func:`overhang_tradeoff`: its body and fixed fins are solved once)."""
        targets = list(targets)
        moving = tuple(self.params0)
        flow = None if flows is None else flows.get(moving)
        if flow is None:
            flow = TargetFlow(self.vehicle, targets, moving)
            if flows is not None:
                flows[moving] = flow
        fixed_min_x = {
            c.name: float(np.min(np.asarray(c.vertices_m)[:, 0]))
            for c in self.vehicle.control_surfaces
            if c.name not in self.params0
        }
        names = [c.name for c in self.vehicle.control_surfaces]

        def residuals(thetas):
            cols = self.fin_columns(thetas)
            n = np.shape(np.atleast_2d(thetas))[0]
            every = fin_plates({k: np.concatenate([cols[name][k] for name in self.params0]) for k in FIN_COLUMNS})
            plates = {name: every.take(slice(j * n, (j + 1) * n)) for j, name in enumerate(self.params0)}
            qs = flow.quantities(plates)
            r = [t.residuals(q) for t, q in zip(targets, qs, strict=True)]
            if self.max_overhang_m is not None:
                # overhang_m per surface, base x - the aftmost vertex x, the largest of all surfaces
                pen = []
                for i in range(n):
                    oh = max(
                        self.base_x - (fixed_min_x[n] if n in fixed_min_x else float(plates[n].min_x_m[i]))
                        for n in names
                    )
                    pen.append(max(0.0, oh - self.max_overhang_m) / OVERHANG_PENALTY_M)
                r.append(np.array(pen)[:, None])
            return np.concatenate(r, axis=1)

        return residuals

    def residuals_of(self, theta, targets):
        """The residuals of one parameter set ``theta`` (the fit's reference path: the candidate
        vehicle built, :func:`derivatives` on it)."""
        cand, _ = self.candidate(theta)
        qs = derivatives(cand, targets)
        r = [t.residuals(q) for t, q in zip(targets, qs, strict=True)]
        if self.max_overhang_m is not None:
            oh = max(self.overhangs(cand).values())
            r.append(np.array([max(0.0, oh - self.max_overhang_m) / OVERHANG_PENALTY_M]))
        return np.concatenate(r)

    def theta0(self) -> np.ndarray:
        return np.array([getattr(self.params0[f.fin], f.param) for f in self.free])

    # -- checks on the bounds ------------------------------------------------------------

    def _range(self, name, param):
        """[lo, hi] a parameter of fin ``name`` may take (its fixed value if not free)."""
        leader, sign = (self.mirror[name], -1.0) if name in self.mirror else (name, 1.0)
        for f in self.free:
            if f.fin == leader and f.param == param:
                lo, hi = f.lo, f.hi
                break
        else:
            v = getattr(self.params0.get(leader) or fingeo.fin_parameters(self.templates[leader]), param)
            lo = hi = v
        if sign < 0 and param in ("y_m", "cant_deg"):
            lo, hi = -hi, -lo
        return lo, hi

    def _check_placement(self):
        v = self.vehicle
        moving = set(self.params0)
        # a root off the body: the (x, y) box of every moving root inside the planform
        for name in sorted(moving, key=lambda n: (n in self.mirror, n)):  # a fin's own bounds first
            xs, ys = self._range(name, "x_m"), self._range(name, "y_m")
            label = (
                f"bounds[{name!r}]"
                if name not in self.mirror
                else f"bounds[{self.mirror[name]!r}] (mirrored onto {name!r})"
            )
            surface = self.root_on.get(name)
            if surface is not None:
                fingeo.surface_plane_z_m(v, surface, 0.0, 0.0)  # InputError if edge-on
            corners_x, corners_y = np.meshgrid(np.array(xs), np.array(ys))
            inside = fingeo.on_planform(v, corners_x, corners_y, surface)
            if not inside.all():
                i = np.flatnonzero(~inside.ravel())[0]
                what = f"body surface {surface!r}" if surface else "the body's planform"
                raise InputError(
                    f"{label} x_m {list(xs)}, y_m {list(ys)}: the root can leave {what} "
                    f"(corner x = {corners_x.ravel()[i]:g}, y = {corners_y.ravel()[i]:g} m is off it): "
                    "a root off the body"
                )
        # overlapping fins: two roots whose y ranges and root-chord x ranges both intersect
        names = [c.name for c in v.control_surfaces]
        boxes = {}
        for name in names:
            if name in moving:
                xs, ys, cs = self._range(name, "x_m"), self._range(name, "y_m"), self._range(name, "root_chord_m")
                boxes[name] = (xs[0] - cs[1], xs[1], ys[0], ys[1])
            else:
                verts = np.asarray(self.templates[name].vertices_m)
                p = fingeo.fin_parameters(self.templates[name])
                y0 = (p.y_m, p.y_m) if p is not None else (verts[:, 1].min(), verts[:, 1].max())
                boxes[name] = (verts[:, 0].min(), verts[:, 0].max(), y0[0], y0[1])
        order = sorted(names, key=lambda n: (n in self.mirror, n not in moving))  # own bounds first
        for i, a in enumerate(order):
            for b in order[i + 1 :]:
                if a not in moving and b not in moving:
                    continue
                ba, bb = boxes[a], boxes[b]
                if ba[0] < bb[1] and bb[0] < ba[1] and ba[2] <= bb[3] and bb[2] <= ba[3]:
                    culprit = a if a in moving else b
                    leader = self.mirror.get(culprit, culprit)
                    label = f"bounds[{leader!r}]" + (f" (mirrored onto {culprit!r})" if culprit != leader else "")
                    raise InputError(
                        f"{label} let fins {a!r} and {b!r} overlap: their roots' y ranges "
                        f"[{ba[2]:g}, {ba[3]:g}] and [{bb[2]:g}, {bb[3]:g}] m intersect where their root "
                        "chords overlap in x; narrow the y_m (or x_m) bounds"
                    )

    def free_fins(self):
        return {f.fin for f in self.free}


def _active_bounds(problem, theta, overhang, rtol=1e-4) -> list:
    out = []
    for f, x in zip(problem.free, theta, strict=True):
        span = f.hi - f.lo
        if x <= f.lo + rtol * span:
            out.append(f"{f.fin}.{f.param} at lower bound {f.lo:g}")
        elif x >= f.hi - rtol * span:
            out.append(f"{f.fin}.{f.param} at upper bound {f.hi:g}")
    if problem.max_overhang_m is not None and overhang >= problem.max_overhang_m - 1e-3:
        out.append(f"overhang at its limit {problem.max_overhang_m:g} m")
    return out


#: Relative step of the forward differences of the fit's Jacobian (in the unit-box variables).
DIFF_STEP = 1e-6


def _forward_difference_jacobian(batch, u, rel_step, lb=0.0, ub=1.0):
    """The Jacobian (m, n) of the residuals at ``u`` (n,) by forward differences, all n + 1
    points in one call ``batch(us)`` (us (n + 1, n) -> residuals (n + 1, m)).

    The steps, their flips at the box [lb, ub] and the differences are those of
    ``scipy.optimize.least_squares(..., jac="2-point", diff_step=rel_step)`` (scipy's
    ``approx_derivative``: ``h = rel_step sign(u) |u|``, ``sqrt(eps) sign(u) max(1, |u|)``
    where that step vanishes, a step that would leave the box reversed, columns
    ``(f(u + h_i e_i) - f(u)) / ((u_i + h_i) - u_i)``), and so is the memory layout of the
    result, so the fit follows the same path as with scipy's differences (tested)."""
    return _jacobian_from(_difference_points(u, rel_step, lb, ub), batch)


def _difference_points(u, rel_step, lb=0.0, ub=1.0) -> np.ndarray:
    """``u`` and its n forward-difference neighbours, (n + 1, n) (:func:`_forward_difference_jacobian`)."""
    u = np.asarray(u, dtype=float)
    n = u.size
    sign = (u >= 0).astype(float) * 2 - 1
    h = rel_step * sign * np.abs(u)
    dx = (u + h) - u
    h = np.where(dx == 0, np.finfo(np.float64).eps ** 0.5 * sign * np.maximum(1.0, np.abs(u)), h)
    lb = np.broadcast_to(np.asarray(lb, dtype=float), u.shape)
    ub = np.broadcast_to(np.asarray(ub, dtype=float), u.shape)
    x = u + h
    violated = (x < lb) | (x > ub)
    fitting = np.abs(h) <= np.maximum(u - lb, ub - u)
    h[violated & fitting] *= -1
    forward = (ub - u >= u - lb) & ~fitting
    h[forward] = (ub - u)[forward]
    backward = (ub - u < u - lb) & ~fitting
    h[backward] = -(u - lb)[backward]
    points = np.repeat(u[None, :], n + 1, axis=0)
    for i in range(n):
        points[1 + i, i] = u[i] + h[i]
    return points


def _jacobian_from(points, f) -> np.ndarray:
    """The forward-difference Jacobian (m, n) from the points of :func:`_difference_points` and
    the residuals there, (n + 1, m) (or a function that gives them)."""
    if callable(f):
        f = f(points)
    u = points[0]
    n = u.size
    jt = np.empty((n, f.shape[1]))
    for i in range(n):
        jt[i] = (f[1 + i] - f[0]) / (points[1 + i, i] - u[i])
    if f.shape[1] == 1:
        return np.atleast_2d(np.ravel(jt))
    return jt.T


class _Residuals:
    """The fit's residuals and Jacobian in the unit-box variables u (theta = lo + u scale), on a
    batched residual function ``batch(thetas)`` (:meth:`_Problem.residual_function`).

    :meth:`residuals` evaluates u together with its forward-difference neighbours (one batch,
    little dearer than u alone) and keeps the Jacobian: least_squares asks for the Jacobian at
    every point whose step it accepts, right after evaluating it, so :meth:`jacobian` mostly
    returns the one kept.  Rows of a batch are independent, so the numbers are the same as
    evaluating each point alone."""

    def __init__(self, batch, lo, scale):
        self.batch = batch
        self.lo = lo
        self.scale = scale
        self._kept = None

    def _evaluate(self, u):
        points = _difference_points(u, DIFF_STEP)
        f = self.batch(self.lo + points * self.scale)
        self._kept = (points[0].copy(), _jacobian_from(points, f))
        return f[0]

    def residuals(self, u):
        return self._evaluate(u)

    def jacobian(self, u):
        if self._kept is None or not np.array_equal(self._kept[0], u):
            self._evaluate(u)
        assert self._kept is not None
        return self._kept[1]


def fit_fins(
    vehicle,
    targets,
    bounds,
    *,
    mirror=None,
    root_on=None,
    max_overhang_m=None,
    x0=None,
    n_starts=3,
    seed=0,
    warn=True,
    max_nfev=400,
    _reference=False,
    _flows=None,
) -> FinFit:
    """Fit fin parameters of ``vehicle`` to ``targets`` within ``bounds`` (module docstring).

    Parameters
    ----------
    vehicle : Vehicle or name/path
        The base vehicle; its fins (``shape = "fin"`` surfaces) are what moves.
    targets : sequence of :class:`Target`
    bounds : mapping fin name -> {parameter: (lo, hi)}
        The free parameters (names of :data:`hsv_jsbsim.vehicle.fins.FIN_PARAMETERS`) and their
        box bounds; every other parameter keeps its value.
    mirror : mapping fin name -> fin name, optional
        ``{follower: leader}``: the follower is kept the mirror image of the leader (y and cant
        negated); it takes no bounds of its own.
    root_on : mapping fin name -> body surface name, optional
        Keep that fin's root chord on the plane of the named body surface
        (:func:`hsv_jsbsim.vehicle.fins.root_contact_z_m`: the horizontal root chord touches
        the plane where it is deepest under the body and is nowhere inside it); its x, y bounds
        must keep the root leading edge on the surface.
    max_overhang_m : float, optional
        Largest distance [m] any control surface's trailing edge may reach behind the base.
    x0 : mapping {(fin, parameter): value}, optional
        Start values (default: the vehicle's).  ``n_starts - 1`` further starts: the middle of
        the bounds and seeded random points inside them; the best result is kept.
    warn : bool
        Warn with :class:`UnreachableTargetWarning` if a target is not met.

    Returns a :class:`FinFit`.  Raises InputError for infeasible bounds (they name the bound).

    The residuals of a candidate layout and of its forward-difference neighbours are evaluated
    in one batched call (:mod:`hsv_jsbsim.stability.fin_batch`), with the steps of scipy's
    ``jac="2-point"``; ``_reference=True`` (private) takes the former path, one candidate
    vehicle at a time through :func:`derivatives` and scipy's own differences, which gives the
    same fit (``tests/test_fin_batch.py``) about ten to twenty times slower.
    """
    vehicle = load_vehicle(vehicle)
    targets = list(targets)
    if not targets:
        raise InputError("fit_fins: give at least one target")
    for t in targets:
        if not isinstance(t, Target):
            raise InputError(f"fit_fins: targets must be Target objects, got {type(t).__name__}")
    problem = _Problem(vehicle, bounds, mirror, root_on, max_overhang_m)
    scale = problem.hi - problem.lo

    start = problem.theta0()
    if x0 is not None:
        for (fin, param), val in dict(x0).items():
            idx = [i for i, f in enumerate(problem.free) if f.fin == fin and f.param == param]
            if not idx:
                raise InputError(f"x0: ({fin!r}, {param!r}) is not a free parameter")
            start[idx[0]] = float(val)
    rng = np.random.default_rng(seed)
    starts = [np.clip((start - problem.lo) / scale, 0.0, 1.0)]
    if n_starts >= 2:
        starts.append(np.full(len(problem.free), 0.5))
    starts += [rng.uniform(0.05, 0.95, len(problem.free)) for _ in range(max(0, n_starts - 2))]
    if _reference:
        # the one-set-at-a-time path (the candidate vehicle built, derivatives() on it) with
        # scipy's own forward differences: the reference the batched path is tested against
        def fun(u):
            return problem.residuals_of(problem.lo + u * scale, targets)

        jac: Any = "2-point"
    else:
        batched = _Residuals(problem.residual_function(targets, _flows), problem.lo, scale)
        fun, jac = batched.residuals, batched.jacobian

    best, nfev = None, 0
    for u0 in starts:
        sol = least_squares(
            fun,
            u0,
            jac=jac,
            bounds=(0.0, 1.0),
            x_scale=1.0,
            diff_step=DIFF_STEP,
            max_nfev=max_nfev,
            xtol=1e-10,
            ftol=1e-12,
            gtol=1e-12,
        )
        nfev += int(sol.nfev)
        if best is None or sol.cost < best.cost - 1e-15:
            best = sol
    assert best is not None  # the first start always runs
    theta = problem.lo + best.x * scale
    fitted, params = problem.candidate(theta)
    qs = derivatives(fitted, targets)
    rows = []
    for t, q in zip(targets, qs, strict=True):
        met = t.met(q)
        for i in range(q.size):
            err = 100.0 * (q[i] - t.value) / t.value if t.value is not None else np.nan
            rows.append(
                dict(
                    label=t.label,
                    quantity=t.quantity,
                    unit=QUANTITIES[t.quantity],
                    kind=t.kind,
                    mach=float(t.mach[i]),
                    altitude_m=float(t.altitude_m[i]),
                    alpha_deg=float(t.alpha_deg[i]),
                    goal=t.goal,
                    value=float(q[i]),
                    error_pct=float(err),
                    met=bool(met[i]),
                )
            )
    table = pd.DataFrame(rows)
    overhangs = problem.overhangs(fitted)
    oh = max(overhangs.values())
    met_all = bool(table["met"].all())
    if problem.max_overhang_m is not None and oh > problem.max_overhang_m + 1e-3:
        met_all = False
    fit = FinFit(
        vehicle=fitted,
        parameters=params,
        initial_parameters={k: problem.params0[k] for k in params},
        residuals=table,
        active_bounds=_active_bounds(problem, theta, oh),
        overhang_m=float(oh),
        overhang_by_surface_m=overhangs,
        max_overhang_m=problem.max_overhang_m,
        met=met_all,
        cost=float(best.cost),
        success=bool(best.success),
        message=str(best.message),
        nfev=nfev,
        free=[f"{f.fin}.{f.param}" for f in problem.free],
    )
    if warn and not met_all:
        bad = table[~table["met"]]
        worst = "; ".join(
            f"{r.label} at M {r.mach:g}, h {r.altitude_m / 1000:g} km: {r.value:.4g} {r.unit} "
            f"(goal {r.kind} {r.goal:g})"
            for r in bad.head(4).itertuples(index=False)
        )
        extra = "" if oh <= (problem.max_overhang_m or np.inf) + 1e-3 else f"; overhang {oh:.3f} m over the limit"
        warnings.warn(
            f"fin fit: {len(bad)} of {len(table)} target condition(s) not met within the bounds "
            f"(best fit returned; active bounds: {', '.join(fit.active_bounds) or 'none'}): {worst}{extra}",
            UnreachableTargetWarning,
            stacklevel=2,
        )
    return fit


def overhang_tradeoff(vehicle, targets, bounds, overhangs_m, *, progress=None, **kwargs) -> pd.DataFrame:
    """A Pareto sweep: :func:`fit_fins` under each overhang limit in ``overhangs_m`` [m] (from the
    loosest down; at each limit the better of a start from the previous limit's fit and one from
    the base vehicle's fins), the match error against the overhang.  ``progress``: an optional
    ``callback(done, total)`` called after each limit (``hsv vehicle fit`` draws its bar).

    Columns: max_overhang_m, overhang_m (reached), rms_error_pct (over the equality targets'
    conditions), max_abs_error_pct, one ``error_pct: <label>`` column per equality-target
    condition, bound_violation (largest scaled violation of the bound targets, 0 if none),
    met.  No warnings (the ``met`` column says it)."""
    limits = np.sort(np.atleast_1d(np.asarray(overhangs_m, dtype=float)))
    if limits.size == 0 or not np.all(np.isfinite(limits)):
        raise InputError(f"overhangs_m must be finite numbers, got {overhangs_m!r}")
    vehicle = load_vehicle(vehicle)
    kwargs = dict(kwargs)
    kwargs.pop("max_overhang_m", None)
    kwargs.setdefault("_flows", {})  # every fit has the same vehicle, targets and moving fins
    rows, x0 = [], kwargs.pop("x0", None)
    n_first = kwargs.pop("n_starts", 3)
    if progress is not None:
        progress(0, limits.size)
    for done, lim in enumerate(limits[::-1], start=1):  # from the loosest limit down
        # two starts per limit: warm (the previous limit's fit) and the base vehicle's fins; the
        # better is kept (a warm start alone follows one branch of local minima down the sweep)
        fits = [
            fit_fins(
                vehicle,
                targets,
                bounds,
                max_overhang_m=float(lim),
                x0=x0,
                n_starts=1 if x0 else n_first,
                warn=False,
                **kwargs,
            )
        ]
        if x0 is not None:
            fits.append(fit_fins(vehicle, targets, bounds, max_overhang_m=float(lim), n_starts=1, warn=False, **kwargs))
        fit = min(fits, key=lambda f: f.cost)
        x0 = {tuple(k.split(".", 1)): getattr(fit.parameters[k.split(".", 1)[0]], k.split(".", 1)[1]) for k in fit.free}
        eq = fit.residuals[fit.residuals["kind"] == "value"]
        row = dict(
            max_overhang_m=float(lim),
            overhang_m=fit.overhang_m,
            rms_error_pct=float(np.sqrt(np.mean(eq["error_pct"] ** 2))) if len(eq) else np.nan,
            max_abs_error_pct=float(np.max(np.abs(eq["error_pct"]))) if len(eq) else np.nan,
        )
        for r in eq.itertuples(index=False):
            row[f"error_pct: {r.label}"] = r.error_pct
        bnd = fit.residuals[fit.residuals["kind"] != "value"]
        row["bound_violation"] = (
            float(
                np.max(
                    np.where(bnd["kind"] == "minimum", bnd["goal"] - bnd["value"], bnd["value"] - bnd["goal"]).clip(0)
                )
            )
            if len(bnd)
            else 0.0
        )
        row["met"] = fit.met
        rows.append(row)
        if progress is not None:
            progress(done, limits.size)
    return pd.DataFrame(rows[::-1])


# --------------------------------------------------------------------------------------
# the targets file


@dataclass(frozen=True)
class FitSpec:
    """A targets file read by :func:`load_fit_spec`: base vehicle path, fitted vehicle's name and
    description, targets, bounds, mirror, root_on, max_overhang_m, tradeoff_overhangs_m."""

    base_vehicle: Vehicle
    base_vehicle_path: Path
    name: str
    description: str
    targets: tuple
    bounds: dict
    mirror: dict
    root_on: dict
    max_overhang_m: float | None
    tradeoff_overhangs_m: tuple
    source: Path

    def fit(self, **kwargs) -> FinFit:
        return fit_fins(
            self.base_vehicle,
            self.targets,
            self.bounds,
            mirror=self.mirror,
            root_on=self.root_on,
            max_overhang_m=self.max_overhang_m,
            **kwargs,
        )

    def tradeoff(self, **kwargs) -> pd.DataFrame:
        return overhang_tradeoff(
            self.base_vehicle,
            self.targets,
            self.bounds,
            self.tradeoff_overhangs_m,
            mirror=self.mirror,
            root_on=self.root_on,
            **kwargs,
        )


def _numbers(t: Table, key, default=...):
    if not t.has(key):
        return t.get(key, float, default)
    raw = t.data[key]
    if isinstance(raw, list):
        val = t.get(key, list)
        if not val or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in val):
            raise InputError(f"{t.source}: key {t.key(key)!r} must be a number or a non-empty array of numbers")
        return np.array(val, dtype=float)
    return t.get(key, float)


def load_fit_spec(path) -> FitSpec:
    """Read a targets file (format in the module docstring); strict about keys and types."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"targets file {str(path)!r} does not exist")
    top = Table(read_toml(path), "", str(path))
    base_name = top.get("base_vehicle", str)
    candidate = path.parent / base_name
    base_path = candidate if candidate.is_file() else None
    base = load_vehicle(candidate if base_path is not None else base_name)
    if base.source is None or not str(base.source).endswith(".toml"):
        raise InputError(f"{path}: base_vehicle {base_name!r} must be a vehicle TOML file (the fitted file extends it)")
    name = top.get("name", str)
    description = top.get("description", str, f"{base.name} with fins fitted to {path.name}")
    max_oh = top.get("max_overhang_m", float, None)
    trade = top.get("tradeoff_overhangs_m", list, [])
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in trade):
        raise InputError(f"{path}: tradeoff_overhangs_m must be an array of numbers")
    targets = []
    for i, item in enumerate(top.get("target", list)):
        t = Table(item, f"target[{i}]", str(path))
        kw = dict(
            quantity=t.get("quantity", str),
            mach=_numbers(t, "mach"),
            altitude_m=_numbers(t, "altitude_m", 20000.0),
            alpha_deg=_numbers(t, "alpha_deg", 0.0),
        )
        for k in ("value", "minimum", "maximum", "scale", "tolerance"):
            kw[k] = t.get(k, float, None)
        kw["weight"] = t.get("weight", float, 1.0)
        kw["tolerance_pct"] = t.get("tolerance_pct", float, 5.0)
        kw["label"] = t.get("label", str, "")
        t.finish()
        try:
            targets.append(Target(**kw))
        except InputError as exc:
            raise InputError(f"{path}: target[{i}]: {exc}") from None
    bounds, mirror, root_on = {}, {}, {}
    for i, item in enumerate(top.get("fin", list)):
        t = Table(item, f"fin[{i}]", str(path))
        fname = t.get("name", str)
        b = t.sub("bounds", None)
        if b is not None:
            tab = {}
            for k in list(b.data):
                tab[k] = tuple(b.vector(k, 2))
            b.finish()
            bounds[fname] = tab
        mirrored_by = t.get("mirrored_by", str, None)
        if mirrored_by is not None:
            mirror[mirrored_by] = fname
        surf = t.get("root_on", str, None)
        if surf is not None:
            root_on[fname] = surf
            if mirrored_by is not None:
                root_on[mirrored_by] = surf
        t.finish()
    top.finish()
    try:
        return FitSpec(
            base_vehicle=base,
            base_vehicle_path=Path(base.source),
            name=name,
            description=description,
            targets=tuple(targets),
            bounds=bounds,
            mirror=mirror,
            root_on=root_on,
            max_overhang_m=max_oh,
            tradeoff_overhangs_m=tuple(float(x) for x in trade),
            source=path,
        )
    except InputError as exc:  # pragma: no cover - dataclass has no checks of its own
        raise InputError(f"{path}: {exc}") from None
