"""Trapezoidal fins as parameters: read them back from a vehicle, rebuild them, place them on the
body, and write a vehicle file with new fins.

This is the geometry half of fin design (no aerodynamics here: the fit against facet-flow
derivatives is :mod:`hsv_jsbsim.stability.fins`, a layer above).  A fin is the
``shape = "fin"`` control surface of :meth:`hsv_jsbsim.vehicle.geometry.ControlSurface.fin`:
root leading edge (x, y, z) [m], root and tip chords [m] along -x, span [m] along
s = (0, sin cant, cos cant), leading-edge sweep [deg], cant [deg] from straight down towards +y,
and the hinge fraction of the root chord.  A ``ControlSurface`` keeps only its vertices, so
:func:`fin_parameters` recovers the parameters from them (exactly, checked by rebuilding).

Fins are massless (``Vehicle.mass_properties`` integrates the closed body only), so moving or
resizing them changes no mass property.

Body axes, metres: x forward (nose at the largest x), y right, z down.  The base is the plane
x = min over the body's vertices of x; a fin's *overhang* is how far its trailing edge reaches
behind it, ``x_base - min(x of the fin's vertices)`` [m] (negative: wholly ahead of the base).
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.vehicle.geometry import ControlSurface, Vehicle

__all__ = [
    "FIN_PARAMETERS",
    "FinParameters",
    "fin_parameters",
    "build_fin",
    "mirror_parameters",
    "base_x_m",
    "overhang_m",
    "surface_plane_z_m",
    "root_contact_z_m",
    "on_planform",
    "with_control_surfaces",
    "vehicle_toml_text",
]

#: The fin parameters a fit may move, with their units in the names.
FIN_PARAMETERS = ("x_m", "y_m", "z_m", "cant_deg", "span_m", "root_chord_m", "tip_chord_m", "le_sweep_deg")


@dataclass(frozen=True)
class FinParameters:
    """The numbers of a ``shape = "fin"`` control surface (see the module docstring).

    x_m, y_m, z_m: root leading edge [m]; cant_deg, le_sweep_deg [deg]; span_m, root_chord_m,
    tip_chord_m [m]; hinge_chord_fraction [1].
    """

    x_m: float
    y_m: float
    z_m: float
    cant_deg: float
    span_m: float
    root_chord_m: float
    tip_chord_m: float
    le_sweep_deg: float
    hinge_chord_fraction: float = 0.5

    def with_values(self, **values) -> FinParameters:
        """A copy with some parameters replaced (names of :data:`FIN_PARAMETERS`)."""
        bad = set(values) - set(FIN_PARAMETERS)
        if bad:
            raise InputError(f"unknown fin parameter(s) {sorted(bad)}; fin parameters are {', '.join(FIN_PARAMETERS)}")
        return replace(self, **{k: float(v) for k, v in values.items()})

    def as_dict(self) -> dict:
        return asdict(self)


def fin_parameters(surface: ControlSurface, tol_m: float = 1e-9) -> FinParameters | None:
    """The fin parameters of ``surface``, or None if it is not a trapezoidal fin of
    :meth:`ControlSurface.fin` (checked by rebuilding it and comparing vertices within ``tol_m``)."""
    v = np.asarray(surface.vertices_m, dtype=float)
    if v.shape[0] not in (3, 4):
        return None
    le, tip_le = v[0], v[1]
    root_te = v[-1]
    tip_te = v[2] if v.shape[0] == 4 else tip_le
    d = tip_le - le
    span = float(math.hypot(d[1], d[2]))
    root_chord = float(le[0] - root_te[0])
    if span <= 0 or root_chord <= 0:
        return None
    cant = math.degrees(math.atan2(d[1], d[2]))
    sweep = math.degrees(math.atan2(-d[0], span))
    hinge = float((le[0] - surface.hinge_point_m[0]) / root_chord)
    p = FinParameters(
        x_m=float(le[0]),
        y_m=float(le[1]),
        z_m=float(le[2]),
        cant_deg=cant,
        span_m=span,
        root_chord_m=root_chord,
        tip_chord_m=float(tip_le[0] - tip_te[0]),
        le_sweep_deg=sweep,
        hinge_chord_fraction=hinge,
    )
    try:
        rebuilt = build_fin(surface, p)
    except InputError:
        return None
    if rebuilt.vertices_m.shape != v.shape or np.max(np.abs(rebuilt.vertices_m - v)) > tol_m:
        return None
    if np.max(np.abs(rebuilt.hinge_point_m - surface.hinge_point_m)) > tol_m:
        return None
    return p


def build_fin(template: ControlSurface, params: FinParameters) -> ControlSurface:
    """A fin with ``params`` and the name, channels and deflection limits of ``template``."""
    return ControlSurface.fin(
        template.name,
        root_leading_edge_m=[params.x_m, params.y_m, params.z_m],
        root_chord_m=params.root_chord_m,
        tip_chord_m=params.tip_chord_m,
        span_m=params.span_m,
        le_sweep_deg=params.le_sweep_deg,
        cant_deg=params.cant_deg,
        hinge_chord_fraction=params.hinge_chord_fraction,
        deflection_limits_deg=template.deflection_limits_deg,
        channels=template.channels,
    )


def mirror_parameters(params: FinParameters) -> FinParameters:
    """The mirror image of a fin in the x-z plane (y -> -y, cant -> -cant)."""
    return replace(params, y_m=-params.y_m, cant_deg=-params.cant_deg)


def base_x_m(vehicle: Vehicle) -> float:
    """x [m] of the body's base plane: the smallest x of its vertices."""
    return float(np.min(np.asarray(vehicle.vertices_m)[:, 0]))


def overhang_m(vehicle: Vehicle, surface: ControlSurface) -> float:
    """How far ``surface`` reaches behind the body's base [m] (negative: ahead of it)."""
    return base_x_m(vehicle) - float(np.min(np.asarray(surface.vertices_m)[:, 0]))


def _surface_polygon(vehicle: Vehicle, name: str) -> np.ndarray:
    """The distinct vertices (k, 3) of the body surface ``name``."""
    mask = vehicle.facets.surface_mask(name)
    idx = np.unique(np.asarray(vehicle.faces)[mask].ravel())
    return np.asarray(vehicle.vertices_m, dtype=float)[idx]


def surface_plane_z_m(vehicle: Vehicle, name: str, x_m, y_m):
    """z [m] of the plane of body surface ``name`` at (x_m, y_m) [m] (broadcast); InputError if
    the surface is edge-on seen from below (its normal has no z part, e.g. a side or the base)."""
    mask = vehicle.facets.surface_mask(name)
    n = np.asarray(vehicle.facets.normals)[mask][0]
    p0 = np.asarray(vehicle.facets.centroids_m)[mask][0]
    if abs(n[2]) < 1e-6:
        raise InputError(
            f"body surface {name!r} is edge-on in z (normal {np.round(n, 4).tolist()}): a fin root "
            "cannot be placed on it by (x, y)"
        )
    x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    return p0[2] - (n[0] * (x - p0[0]) + n[1] * (y - p0[1])) / n[2]


def root_contact_z_m(vehicle: Vehicle, name: str, params) -> float:
    """z [m] that puts the root chord of a fin with parameters ``params`` (a
    :class:`FinParameters`: leading edge x, y, root chord along -x) against the plane of body
    surface ``name`` without entering the body: the largest plane z over the part of the chord
    under the body (from the leading edge to the trailing edge or the base, whichever comes
    first).  On a surface that slopes down towards the base (the HTV-2-like lower surface) that
    is the plane's z at the base or the trailing edge; the leading edge then hangs just below."""
    x_le = float(params.x_m)
    x_aft = max(x_le - float(params.root_chord_m), base_x_m(vehicle))
    z = surface_plane_z_m(vehicle, name, np.array([x_le, min(x_aft, x_le)]), float(params.y_m))
    return float(np.max(z))


def on_planform(vehicle: Vehicle, x_m, y_m, surface: str | None = None, tol_m: float = 1e-9):
    """True where (x_m, y_m) [m] lies inside the x-y projection of body surface ``surface``, or of
    the whole body (the convex hull of its vertices; the shipped bodies are convex) without one."""
    pts = _surface_polygon(vehicle, surface) if surface else np.asarray(vehicle.vertices_m, dtype=float)
    hull = _convex_hull_2d(pts[:, :2])
    x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    inside = np.ones(np.broadcast(x, y).shape, dtype=bool)
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        inside &= cross >= -tol_m * max(1.0, float(np.hypot(*(b - a))))
    return inside


def _convex_hull_2d(points) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=float), 12))))
    if len(pts) < 3:
        raise InputError("a planform needs at least 3 distinct points in x-y")

    def half(seq):
        out: list[tuple[float, ...]] = []
        for p in seq:
            while (
                len(out) >= 2
                and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0]))
                <= 0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def with_control_surfaces(vehicle: Vehicle, surfaces) -> Vehicle:
    """A vehicle like ``vehicle`` with its control surfaces replaced by ``surfaces`` (same body,
    reference values, SAS and mass properties: the fins are massless).  A shallow copy: it
    shares the body mesh and the cached mass properties, which fins do not change."""
    surfaces = tuple(surfaces)
    names = [c.name for c in surfaces]
    if len(set(names)) != len(names):
        raise InputError(f"vehicle {vehicle.name!r}: two control surfaces share a name in {names}")
    out = copy.copy(vehicle)
    out.control_surfaces = surfaces
    return out


# --------------------------------------------------------------------------------------
# writing a vehicle file with new control surfaces


def _num(x: float) -> str:
    """A TOML number that reads back to the same float, shortest form (e.g. 0.2, -3.3322)."""
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"cannot write the non-finite number {x!r} to a vehicle file")
    text = format(x, ".10g")
    return text if any(c in text for c in ".en") else text + ".0"


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _surface_toml(surface: ControlSurface, comment: str = "") -> list[str]:
    lines = ["", "[[control_surface]]"]
    lines += [f"# {c}" for c in comment.splitlines() if c.strip()]
    lines.append(f'name = "{surface.name}"')
    p = fin_parameters(surface)
    if p is not None:
        lines += [
            'shape = "fin"',
            f"root_leading_edge_m = {_vec([p.x_m, p.y_m, p.z_m])}",
            f"root_chord_m = {_num(p.root_chord_m)}",
            f"tip_chord_m = {_num(p.tip_chord_m)}",
            f"span_m = {_num(p.span_m)}",
            f"le_sweep_deg = {_num(p.le_sweep_deg)}",
            f"cant_deg = {_num(p.cant_deg)}",
            f"hinge_chord_fraction = {_num(p.hinge_chord_fraction)}",
        ]
    else:
        lines += [
            'shape = "polygon"',
            "vertices_m = [" + ", ".join(_vec(v) for v in surface.vertices_m) + "]",
            f"hinge_point_m = {_vec(surface.hinge_point_m)}",
            f"hinge_axis = {_vec(surface.hinge_axis)}",
        ]
    lines.append(f"deflection_limits_deg = {_vec(surface.deflection_limits_deg)}")
    lines.append("channels = { " + ", ".join(f"{k} = {_num(g)}" for k, g in surface.channels.items()) + " }")
    return lines


def vehicle_toml_text(
    base_vehicle_path, out_path, name: str, description: str, surfaces, header: str = "", comments: dict | None = None
) -> str:
    """The text of a vehicle file that ``extends`` ``base_vehicle_path`` (written relative to
    ``out_path``'s folder) and replaces its ``control_surface`` list by ``surfaces`` (fins as
    ``shape = "fin"``, others as polygons).  Everything else (body, reference values, mass
    properties, SAS) is the base file's.  ``header``: comment lines at the top; ``comments``:
    surface name -> comment above it."""
    base = Path(base_vehicle_path).resolve()
    out_dir = Path(out_path).resolve().parent
    rel = os.path.relpath(base, out_dir).replace(os.sep, "/")
    for field_name, text in (("name", name), ("description", description)):
        if '"' in text or "\\" in text or "\n" in text:
            raise InputError(f"vehicle {field_name} {text!r} must not contain quotes, backslashes or newlines")
    lines = [f"# {c}" if c.strip() else "#" for c in header.splitlines()]
    lines += [f'extends = "{rel}"', f'name = "{name}"', f'description = "{description}"']
    for s in surfaces:
        lines += _surface_toml(s, (comments or {}).get(s.name, ""))
    return "\n".join(lines) + "\n"
