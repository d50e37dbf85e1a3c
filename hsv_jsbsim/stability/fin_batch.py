"""Fin layouts in batches: the fin fit's target derivatives for many fin-parameter sets in one call.

The fin fit (:mod:`hsv_jsbsim.stability.fins`) evaluates its residuals at thousands of fin
layouts, most of them the finite-difference neighbours of a Jacobian.  One layout at a time,
each evaluation rebuilds the vehicle, re-prepares its body facets, solves the facet flow of the
whole vehicle twice (once more for the p_rms, which the fit does not use) and so spends its time
in per-call overhead on a few dozen facets.  Here everything that does not depend on the moving
fins is solved once per fit (:class:`TargetFlow`): the target conditions, the body's normal
groups and their loads, the control surfaces that stay, the freestream dynamic pressure.  Each
call then builds the plates of the moving fins for all S parameter sets at once
(:func:`fin_plates`) and solves their two faces in one vectorised call of the pressure law.

Same numbers, not just close ones: every operation on a moving fin is the one that
:meth:`hsv_jsbsim.vehicle.geometry.ControlSurface.fin` and :func:`hsv_jsbsim.aero.facetflow.evaluate`
perform on it, element by element (the undeflected plate of ``faces(0)``: its normal, its
centroid through the hinge point, its area), the body part is the same matrix product on the
same array, and the loads are summed in the same order (body, then the control surfaces in the
vehicle's order).  So the quantities equal those of :func:`hsv_jsbsim.stability.fins.derivatives`
(``mathieu_coefficients`` for N_beta, L_beta, Cn_beta, Cl_beta [N m/deg, 1/rad];
``evaluate(..., derivatives=True)`` for Cm_alpha [1/rad]); ``tests/test_fin_batch.py`` checks
that they agree to 1e-12 relative (on the development machine they agree bit for bit).

Body axes, metres, JSBSim signs as in :mod:`hsv_jsbsim.aero.facetflow`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hsv_jsbsim.aero import facetflow
from hsv_jsbsim.aero.atmosphere import atmosphere, check_altitude
from hsv_jsbsim.errors import check_finite
from hsv_jsbsim.prms.levels import BETA_STEP_RAD
from hsv_jsbsim.units import RAD_PER_DEG
from hsv_jsbsim.vehicle.geometry import ControlSurface

__all__ = ["FIN_COLUMNS", "FinPlates", "fin_plates", "parameter_columns", "stack_conditions", "TargetFlow"]

_GAMMA = 1.4
_XHAT = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class FinPlates:
    """The undeflected plates of S trapezoidal fins (arrays over the parameter sets).

    normal (S, 3): unit normal of the plate (right-hand rule over the vertex order, as
    ``ControlSurface.normal``); centroid_m (S, 3) [m]: area centroid; hinge_point_m (S, 3) [m];
    area_m2 (S,) [m^2], one side; min_x_m (S,) [m]: the aftmost vertex x (the overhang is the
    base's x minus it)."""

    normal: np.ndarray
    centroid_m: np.ndarray
    hinge_point_m: np.ndarray
    area_m2: np.ndarray
    min_x_m: np.ndarray

    def __len__(self) -> int:
        return int(self.area_m2.shape[0])

    def take(self, index) -> FinPlates:
        """The plates ``index`` (a slice or index array) of these."""
        return FinPlates(
            *(getattr(self, f)[index] for f in ("normal", "centroid_m", "hinge_point_m", "area_m2", "min_x_m"))
        )


def _cross(a, b):
    """``np.cross(a, b)`` of (..., 3) arrays, the same products and differences in the same
    order (numpy's own implementation), without its axis handling."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


#: The columns of :func:`fin_plates`: the fields of ``FinParameters``.
FIN_COLUMNS = (
    "x_m",
    "y_m",
    "z_m",
    "cant_deg",
    "span_m",
    "root_chord_m",
    "tip_chord_m",
    "le_sweep_deg",
    "hinge_chord_fraction",
)


def parameter_columns(params) -> dict:
    """The parameters of a sequence of ``FinParameters`` as the columns of :func:`fin_plates`."""
    params = list(params)
    return {k: np.array([float(getattr(p, k)) for p in params]) for k in FIN_COLUMNS}


def fin_plates(columns) -> FinPlates:
    """:class:`FinPlates` of S fins with the parameters ``columns`` (a dict of (S,) arrays, the
    names of :data:`FIN_COLUMNS`: those of ``FinParameters``), the numbers of
    ``ControlSurface.fin(...)``'s ``normal``, ``centroid_m``, ``hinge_point_m``, ``area_m2``
    and vertices, for all of them at once with the same operations.

    The parameters must describe valid fins (the fit's bounds ensure it; no checks here).  A
    triangular fin (``tip_chord_m == 0``) is built by ``ControlSurface.fin`` itself."""
    x, y, z, cant, span, rc, tc, sweep, hf = (np.asarray(columns[k], dtype=float) for k in FIN_COLUMNS)
    s = x.size
    # the scalar trigonometry of ControlSurface.fin: math (not numpy) functions, as there
    trig = np.array(
        [
            (math.sin(math.radians(c)), math.cos(math.radians(c)), math.tan(math.radians(w)))
            for c, w in zip(cant.tolist(), sweep.tolist(), strict=True)
        ],
        dtype=float,
    ).reshape(s, 3)
    sin_c, cos_c, tan_sweep = trig.T
    le = np.stack([x, y, z], axis=-1)
    axis = np.stack([np.zeros(s), sin_c, cos_c], axis=-1)
    span_tan = span * tan_sweep
    tip_le = le + span[:, None] * axis - span_tan[:, None] * _XHAT
    verts = np.stack([le, tip_le, tip_le - tc[:, None] * _XHAT, le - rc[:, None] * _XHAT], axis=1)  # (S, 4, 3)
    hinge = le - (hf * rc)[:, None] * _XHAT
    # _polygon_properties (hsv_jsbsim.vehicle.geometry): Newell's vector area, fan centroid
    cr = _cross(verts, verts[:, [1, 2, 3, 0]])  # np.roll(verts, -1) over the vertices
    newell = 0.5 * (((cr[:, 0] + cr[:, 1]) + cr[:, 2]) + cr[:, 3])
    area = np.array([math.sqrt(v.dot(v)) for v in newell])  # np.linalg.norm: sqrt(v.dot(v))
    normal = newell / area[:, None]
    a, b, c = verts[:, 0], verts[:, 1:-1], verts[:, 2:]
    tri = 0.5 * _cross(b - a[:, None, :], c - a[:, None, :])  # (S, 2, 3)
    tri_area = np.array([t @ n for t, n in zip(tri, normal, strict=True)])  # (S, 2), as ``t @ normal`` there
    part = tri_area[:, :, None] * ((a[:, None, :] + b) + c) / 3.0
    centroid = (part[:, 0] + part[:, 1]) / (tri_area[:, 0] + tri_area[:, 1])[:, None]
    min_x = np.min(verts[:, :, 0], axis=1)
    triangles = np.flatnonzero(tc == 0.0)
    for i in triangles:  # three vertices: ControlSurface.fin's own numbers
        cs = ControlSurface.fin(
            "fin",
            root_leading_edge_m=[float(x[i]), float(y[i]), float(z[i])],
            root_chord_m=float(rc[i]),
            tip_chord_m=float(tc[i]),
            span_m=float(span[i]),
            le_sweep_deg=float(sweep[i]),
            cant_deg=float(cant[i]),
            hinge_chord_fraction=float(hf[i]),
        )
        normal[i], centroid[i], hinge[i] = cs.normal, cs.centroid_m, cs.hinge_point_m
        area[i] = cs.area_m2
        min_x[i] = float(np.min(np.asarray(cs.vertices_m)[:, 0]))
    return FinPlates(normal=normal, centroid_m=centroid, hinge_point_m=hinge, area_m2=area, min_x_m=min_x)


def stack_conditions(targets):
    """The concatenated conditions (mach, altitude_m, alpha_deg) of the lateral targets and of
    the Cm_alpha targets, and each target's (is Cm_alpha, slice) in them."""
    lat: list[list] = [[], [], []]
    lon: list[list] = [[], [], []]
    where: list[tuple[bool, slice]] = []
    for t in targets:
        bucket = lon if t.quantity == "Cm_alpha" else lat
        start = sum(len(x) for x in bucket[0])
        for store, arr in zip(bucket, (t.mach, t.altitude_m, t.alpha_deg), strict=True):
            store.append(arr)
        where.append((t.quantity == "Cm_alpha", slice(start, start + t.mach.size)))
    cat = [np.concatenate(b) if b else np.zeros(0) for b in lat], [np.concatenate(b) if b else np.zeros(0) for b in lon]
    return cat[0], cat[1], where


# --------------------------------------------------------------------------------------
# the facet flow at the targets' conditions, body and fixed surfaces once


class _Block:
    """One facet-flow evaluation of :func:`facetflow.evaluate` (no rotation, zero deflections)
    split into its fixed part and the part of the moving surfaces.

    ``c0``: the flattened conditions (nc of them); ``body``: the body's loads (sum Cp A n,
    sum Cp A (r x n)), (nc, 3) each, from the same array and product as ``_solve_uniform``;
    ``fixed[k]``: the loads of control surface k if it stays (else None).  With
    ``derivatives`` the same for the alpha-derivative loads of ``_angle_derivatives``
    (``dbody``, ``dfixed``)."""

    def __init__(self, panels, mach, alpha_rad, beta_rad, moving, derivatives, gamma):
        self.gamma = gamma
        self.derivatives = derivatives
        c0 = facetflow._setup(panels, mach, alpha_rad, beta_rad, None, None, False)
        self.c0 = c0
        plates = facetflow._plates(panels, c0["deltas_deg"])
        sol = facetflow._solve_uniform(panels, c0, plates, gamma, derivatives)
        nb = panels.group_normals.shape[0]
        self.q_over_p = 0.5 * gamma * c0["m"] * c0["m"]
        self.moving = [cs.name in moving for cs in panels.surfaces]

        def parts(cpx):
            body = (cpx[:, :nb] @ panels.group_an, cpx[:, :nb] @ panels.group_arn)
            fixed = [
                None
                if self.moving[k]
                else self._plate_loads(
                    cpx[:, nb + 2 * k] - cpx[:, nb + 2 * k + 1], plates.areas_m2[k], plates.normals[k], plates.arms_m[k]
                )
                for k in range(len(panels.surfaces))
            ]
            return body, fixed

        self.body, self.fixed = parts(sol.cp)
        if derivatives:
            ca, sa, cb = c0["ca"], c0["sa"], c0["cb"]
            self.du_da = np.stack([-sa * cb, np.zeros_like(sa), ca * cb], axis=-1)
            ds_da = np.concatenate(
                [self.du_da @ panels.group_normals.T, *facetflow._plate_sines(c0, plates, self.du_da)], axis=1
            )
            self.dbody, self.dfixed = parts(sol.dcp_ds * ds_da)

    def _plate_loads(self, dcp_face, area, n1, arm):
        """Loads of plates from their faces' Cp difference (..., nc), their areas (...), unit
        normals and arms (..., 3): the loop of ``_solve_uniform``'s ``loads``, (..., nc, 3)."""
        shape, nc = self.c0["shape"], self.c0["nc"]
        lead = dcp_face.shape[:-1]
        dcp = (dcp_face * np.reshape(area, (*lead, 1))).reshape((*lead, *shape, 1))
        rxn = _cross(np.asarray(arm), np.asarray(n1))
        tail = (1,) * len(shape) + (3,)
        return (
            (dcp * np.reshape(n1, (*lead, *tail))).reshape((*lead, nc, 3)),
            (dcp * np.reshape(rxn, (*lead, *tail))).reshape((*lead, nc, 3)),
        )

    def _sines(self, normals, direction):
        """sin(inclination) of the plates' first faces (..., nc) for the wind ``direction``
        (nc, 3): the einsum of ``_plate_sines`` on each plate's broadcast normal."""
        lead = normals.shape[:-1]
        nc = self.c0["nc"]
        rows = np.broadcast_to(normals[..., None, :], (*lead, nc, 3)).reshape(-1, 3)
        d = np.broadcast_to(direction, (*lead, nc, 3)).reshape(-1, 3)
        return np.einsum("ni,ni->n", rows, d).reshape((*lead, nc))

    def loads(self, normals, areas, arms):
        """The loads summed over body and surfaces, ``(f, mo)`` (S, nc, 3) each, and with
        ``derivatives`` their alpha derivatives (else None), for moving surfaces with unit
        normals (S, K, 3), areas (S, K) and arms (S, K, 3) (K: the moving surfaces, in the
        vehicle's order)."""
        gamma = self.gamma
        m = self.c0["m"]
        s1 = self._sines(normals, self.c0["u"])  # (S, K, nc)
        sin_t = np.clip(np.stack([s1, -s1], axis=-1), -1.0, 1.0)  # (S, K, nc, 2)
        m_el = np.broadcast_to(m[:, None], sin_t.shape)
        q = self.q_over_p[:, None]
        if self.derivatives:
            s_hi = np.minimum(sin_t + facetflow.SIN_STEP, 1.0)
            s_lo = np.maximum(sin_t - facetflow.SIN_STEP, -1.0)
            p3 = facetflow.local_pressure(m_el[None], np.arcsin(np.stack([sin_t, s_hi, s_lo])), False, gamma)
            cp3 = (p3 - 1.0) / q
            cp = cp3[0]
            d1 = self._sines(normals, self.du_da)
            dcp = (cp3[1] - cp3[2]) / (s_hi - s_lo) * np.stack([d1, -d1], axis=-1)
        else:
            cp = (facetflow.local_pressure(m_el, np.arcsin(sin_t), False, gamma) - 1.0) / q

        def total(body, fixed, per_face):
            moving = self._plate_loads(per_face[..., 0] - per_face[..., 1], areas, normals, arms)  # (S, K, nc, 3)
            f, mo = body
            j = 0
            for k, is_moving in enumerate(self.moving):
                if is_moving:
                    fk, mk = moving[0][:, j], moving[1][:, j]
                    j += 1
                else:
                    fk, mk = fixed[k]
                f = f + fk
                mo = mo + mk
            return f, mo

        return total(self.body, self.fixed, cp), (total(self.dbody, self.dfixed, dcp) if self.derivatives else None)


class TargetFlow:
    """The facet flow of ``vehicle`` at the conditions of the fit's ``targets`` with the control
    surfaces named in ``moving`` replaced by given plates, for many plate sets at once.

    ``quantities(plates)`` with ``plates`` a dict surface name -> :class:`FinPlates` (S sets
    each, every moving surface) returns, per target, its quantity at its conditions as an
    (S, n_conditions) array in the units of :data:`hsv_jsbsim.stability.fins.QUANTITIES`.
    Fins are massless, so the CG (and the body's facet groups) are the vehicle's for every
    layout."""

    def __init__(self, vehicle, targets, moving, gamma=_GAMMA):
        self.targets = list(targets)
        self.moving = tuple(moving)
        self.gamma = gamma
        lat, lon, self.where = stack_conditions(self.targets)
        panels = facetflow.prepare(vehicle)
        self.panels = panels
        names = [cs.name for cs in panels.surfaces]
        missing = [n for n in self.moving if n not in names]
        if missing:
            raise ValueError(f"no control surface {missing} on {vehicle.name!r}")
        self.index = {n: names.index(n) for n in self.moving}
        self.surface_names = names
        self.lateral = self.longitudinal = None
        if lat[0].size:
            # mathieu_coefficients: its checks, beta = +-h on a leading axis, facet_prms' qbar
            check_altitude(lat[1])
            mach_arr, alpha_rad, _ = facetflow.check_conditions(
                lat[0], np.radians(check_finite("alpha_deg", lat[2])), 0.0
            )
            h = float(BETA_STEP_RAD)
            beta = np.array([h, -h]).reshape((2,) + (1,) * np.broadcast(mach_arr, alpha_rad, lat[1]).ndim)
            self.beta_step = h
            qbar = 0.5 * gamma * atmosphere(lat[1]).pressure_Pa * mach_arr * mach_arr
            self.qsb = qbar * panels.s_ref_m2 * panels.b_ref_m
            self.lateral = _Block(panels, mach_arr, alpha_rad, beta, set(self.moving), False, gamma)
        if lon[0].size:
            m, a, b = facetflow.check_conditions(lon[0], np.radians(lon[2]), 0.0)
            self.longitudinal = _Block(panels, m, a, b, set(self.moving), True, gamma)

    def quantities(self, plates) -> list[np.ndarray]:
        """Each target's quantity (S, n_conditions) for the moving surfaces' ``plates`` (a dict
        name -> :class:`FinPlates`, S sets each)."""
        order = [n for n in self.surface_names if n in self.index]
        normals = np.stack([plates[n].normal for n in order], axis=1)  # (S, K, 3)
        areas = np.stack([plates[n].area_m2 for n in order], axis=1)
        # faces(0): the centroid turned by zero about the hinge, hinge + (centroid - hinge)
        arms = np.stack(
            [
                (plates[n].hinge_point_m + (plates[n].centroid_m - plates[n].hinge_point_m)) - self.panels.cg_m
                for n in order
            ],
            axis=1,
        )
        panels = self.panels
        values: dict = {}
        if self.lateral is not None:
            (_, mo), _ = self.lateral.loads(normals, areas, arms)
            shape = self.lateral.c0["shape"]
            cm = -mo / panels.s_ref_m2
            cl = (cm[..., 0] / panels.b_ref_m).reshape((-1, *shape))
            cn = (cm[..., 2] / panels.b_ref_m).reshape((-1, *shape))
            h = self.beta_step
            cn_beta = (cn[:, 0] - cn[:, 1]) / (2 * h)
            cl_beta = (cl[:, 0] - cl[:, 1]) / (2 * h)
            values.update(
                N_beta=(cn_beta * self.qsb) * RAD_PER_DEG,
                L_beta=(cl_beta * self.qsb) * RAD_PER_DEG,
                Cn_beta=cn_beta,
                Cl_beta=cl_beta,
            )
        if self.longitudinal is not None:
            _, (_, dmo) = self.longitudinal.loads(normals, areas, arms)
            values["Cm_alpha"] = (-dmo / panels.s_ref_m2)[..., 1] / panels.c_ref_m
        return [values[t.quantity][:, sl] for t, (_, sl) in zip(self.targets, self.where, strict=True)]
