"""Faceted vehicle geometry, thin control surfaces and rigid-body mass properties.

A :class:`Vehicle` is a closed, watertight body of flat triangular facets (outward winding)
plus thin control surfaces (:class:`ControlSurface`, massless flat plates with a hinge line,
a deflection range and channel mixing gains).  All coordinates are body axes, metres:
x forward (towards the nose), y right (starboard), z down.

Mass properties are those of a uniform-density solid, computed by trimesh (exact polyhedral
volume integrals, Eberly/Mirtich), unless the vehicle file overrides them.  The inertia is the
standard tensor about the centre of mass::

    I = [[ Ixx, -Ixy, -Ixz],
         [-Ixy,  Iyy, -Iyz],
         [-Ixz, -Iyz,  Izz]],   Ixx = int (y^2 + z^2) dm,  Ixz = +int x z dm,

so ``Ixz = -inertia[0, 2]`` (checked against Tonon's closed form, F. Tonon, "Explicit exact
formulas for the 3-D tetrahedron inertia tensor in terms of its vertex coordinates",
J. Math. Stat. 1(1), 8-11, 2004; trimesh's ``moment_inertia`` is that same tensor).

A rigid body's principal moments satisfy the triangle inequality I1 + I2 >= I3 (because
I1 + I2 - I3 = 2 int r_3^2 dm >= 0, r_3 the coordinate along the third principal axis; on the
diagonal likewise Ix + Iz - Iy = 2 int y^2 dm >= 0).  An inertia that breaks it (like the one
printed in Wei & Huang's note, Ix + Iz = 420.0 < Iy = 548.6 kg m^2) is refused unless the
vehicle file sets ``mass_properties.allow_unphysical = true``; then an
:class:`UnphysicalInertiaWarning` names the broken inequality.

Vehicle file format (TOML), see ``data/vehicles/htv2_like.toml`` for a commented example::

    name = "..."                        # str
    description = "..."                 # str, optional
    extends = "other.toml"              # optional: start from that file (path relative to this
                                        # one); every top-level key given here replaces it whole
    density_kg_m3 = 2000.0              # 1e-3 .. 1e5 (DENSITY_RANGE_KG_M3)
    [reference]   s_ref_m2, b_ref_m, c_ref_m      (> 0, REFERENCE_RANGE)
    [body]        vertices_m = {A = [x, y, z], ...}
                  surfaces   = {ABC = ["A", "C", "B"], ...}   # planar polygons, listed
                               # counter-clockwise seen from outside (outward normal)
    [[control_surface]]
                  name, channels = {elevator = 1.0, ...}, deflection_limits_deg = [lo, hi]
                  shape = "fin": root_leading_edge_m, root_chord_m, tip_chord_m, span_m,
                                 le_sweep_deg, cant_deg, hinge_chord_fraction
                  shape = "polygon": vertices_m, hinge_point_m, hinge_axis
    [mass_properties]  (optional) mass_kg, cg_m, inertia_kg_m2, allow_unphysical, source
    [sas]              (optional) gains, see :data:`SAS_KEYS`

Ranges (every vehicle, file or mesh): the body's largest extent within :data:`BODY_SIZE_RANGE_M`
(1 mm to 10 km), no coordinate beyond :data:`MAX_COORDINATE_M`, the density within
:data:`DENSITY_RANGE_KG_M3`, the reference values within :data:`REFERENCE_RANGE`: outside them
areas, volumes and inertias (up to the fifth power of the size) under- or overflow a float.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from hsv_jsbsim.errors import InputError, check_finite
from hsv_jsbsim.io.files import DATA_DIR, data_path
from hsv_jsbsim.io.reference import PAPER_REFERENCE_PATH, paper_mass_properties
from hsv_jsbsim.io.toml import Table, read_toml_extends
from hsv_jsbsim.names import CHANNELS

__all__ = [
    "CHANNELS",
    "SAS_KEYS",
    "ControlSurface",
    "FacetSet",
    "MassProperties",
    "UnphysicalInertiaWarning",
    "Vehicle",
    "VEHICLES_DIR",
    "PAPER_REFERENCE_PATH",
    "available_vehicles",
    "check_inertia",
    "default_vehicle",
    "load_vehicle",
    "paper_mass_properties",
    "validate_mesh",
]

#: Largest extent of a body [m] the package takes (a wind-tunnel model to beyond any vehicle).
BODY_SIZE_RANGE_M = (1e-3, 1e4)
#: Largest |coordinate| of a vertex [m].
MAX_COORDINATE_M = 1e5
#: Density of the body [kg/m^3] (above any solid: osmium is 22 590).
DENSITY_RANGE_KG_M3 = (1e-3, 1e5)
#: Reference values: ``s_ref_m2`` [m^2], ``b_ref_m`` and ``c_ref_m`` [m].
REFERENCE_RANGE = {"s_ref_m2": (1e-8, 1e10), "b_ref_m": (1e-4, 1e5), "c_ref_m": (1e-4, 1e5)}


def check_body_size(vertices, what: str = "body") -> np.ndarray:
    """``vertices`` as a finite float array; InputError unless the largest extent lies in
    :data:`BODY_SIZE_RANGE_M` and no coordinate exceeds :data:`MAX_COORDINATE_M`."""
    v = check_finite(f"{what} vertices", vertices)
    if v.size == 0:
        return v
    big = float(np.max(np.abs(v)))
    if big > MAX_COORDINATE_M:
        raise InputError(f"{what}: a vertex coordinate is {big:.3g} m, beyond the limit {MAX_COORDINATE_M:g} m")
    size = float(np.max(np.ptp(v.reshape(-1, v.shape[-1]), axis=0)))
    lo, hi = BODY_SIZE_RANGE_M
    if not lo <= size <= hi:
        raise InputError(f"{what}: the body is {size:.3g} m across, outside the range {lo:g} to {hi:g} m")
    return v


def _check_in(where: str, key: str, value: float, lo: float, hi: float) -> float:
    if not lo <= value <= hi:
        raise InputError(f"{where}: {key} = {value!r} is outside the range {lo:g} to {hi:g}")
    return value


#: Folder of the shipped vehicle files (``<name>.toml``).
VEHICLES_DIR = DATA_DIR / "vehicles"
DEFAULT_VEHICLE = "htv2_like"


#: Stability-augmentation gains a vehicle file may give in its ``[sas]`` table (all optional).
#: Units are in the names; sign conventions are documented in ``data/vehicles/htv2_like.toml``.
SAS_KEYS = {
    "roll_hold_enabled": "1.0 (or true) to engage the roll-attitude hold on the aileron channel",
    "roll_hold_phi_command_deg": "commanded roll angle [deg]",
    "roll_hold_kphi_deg_per_deg": "aileron [deg] per deg of roll-angle error (phi_cmd - phi)",
    "roll_hold_kp_deg_per_deg_s": "aileron [deg] per deg/s of roll rate p (subtracted)",
    "yaw_damper_enabled": "1.0 (or true) to engage the yaw damper on the rudder channel",
    "yaw_damper_kr_deg_per_deg_s": "rudder [deg] per deg/s of yaw rate r",
    "sideslip_feedback_enabled": "1.0 (or true) to engage the sideslip feedback on the rudder channel",
    "sideslip_feedback_kbeta_deg_per_deg": "rudder [deg] per deg of sideslip beta (subtracted: adds yaw stiffness)",
    "aileron_rudder_interconnect_enabled": "1.0 (or true) to engage the aileron-rudder interconnect",
    "aileron_rudder_interconnect_k_deg_per_deg": "rudder [deg] per deg of aileron channel "
    "(-Cn_da/Cn_dr: yaw-free roll control)",
    "gain_schedule_qbar_ref_Pa": "dynamic pressure [Pa] at which the lateral feedback gains apply as given; they are "
    "multiplied by min(qbar_ref/qbar, max factor) (0: no schedule)",
    "gain_schedule_max_factor": "largest gain-schedule factor qbar_ref/qbar [1]",
    "lqr_schedule_enabled": "1.0 (or true) to engage the scheduled LQR lateral law over Mach x qbar "
    "(hsv_jsbsim.stability.schedule; designed from the vehicle itself)",
    "lqr_beta_max_deg": "Bryson bound of the LQR on sideslip [deg]",
    "lqr_p_max_deg_s": "Bryson bound of the LQR on roll rate [deg/s]",
    "lqr_r_max_deg_s": "Bryson bound of the LQR on yaw rate [deg/s]",
    "lqr_phi_max_deg": "Bryson bound of the LQR on roll angle [deg]",
    "lqr_aileron_max_deg": "Bryson bound of the LQR on the aileron channel [deg]",
    "lqr_rudder_max_deg": "Bryson bound of the LQR on the rudder channel [deg]",
    "lqr_omega_max_rad_s": "fastest closed-loop lateral root the LQR design allows [1/s]",
    "pitch_schedule_enabled": "1.0 (or true) to fly the pitch SAS with the gains scheduled over Mach x qbar "
    "(short-period pole placement at each breakpoint's trim)",
}


class UnphysicalInertiaWarning(UserWarning):
    """An inertia override that no rigid body can have was accepted on request."""


# --------------------------------------------------------------------------------------
# small vector kernels (vectorised, no loops over points)
# --------------------------------------------------------------------------------------


def _rotate(vectors, axis, angle_rad):
    """Rotate ``vectors`` (..., 3) about unit ``axis`` (3,) by ``angle_rad`` (broadcast).

    Rodrigues' formula, right-hand rule about ``axis``.  ``angle_rad`` of shape S and
    vectors of shape (3,) give (*S, 3).
    """
    v = np.asarray(vectors, dtype=float)
    k = np.asarray(axis, dtype=float)
    a = np.asarray(angle_rad, dtype=float)[..., None]
    c, s = np.cos(a), np.sin(a)
    kxv = np.cross(k, v)
    kdv = np.sum(k * v, axis=-1, keepdims=True)
    return v * c + kxv * s + k * kdv * (1.0 - c)


def _polygon_properties(vertices):
    """Area [m^2], area centroid [m] and unit normal of a planar polygon (k, 3).

    The normal follows the vertex order by the right-hand rule (Newell's method).  Returns
    the maximum distance of a vertex from the best plane as well, for a planarity check.
    """
    p = np.asarray(vertices, dtype=float)
    q = np.roll(p, -1, axis=0)
    newell = 0.5 * np.sum(np.cross(p, q), axis=0)  # vector area
    area = float(np.linalg.norm(newell))
    if area == 0.0:
        return 0.0, p.mean(axis=0), np.zeros(3), 0.0
    normal = newell / area
    # fan triangulation from vertex 0 for the area centroid
    a, b, c = p[0], p[1:-1], p[2:]
    tri_area = 0.5 * np.cross(b - a, c - a) @ normal
    centroid = (tri_area[:, None] * (a + b + c) / 3.0).sum(axis=0) / tri_area.sum()
    offplane = float(np.max(np.abs((p - centroid) @ normal)))
    return area, centroid, normal, offplane


# --------------------------------------------------------------------------------------
# data classes
# --------------------------------------------------------------------------------------


def _readonly(arr):
    arr = np.array(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class FacetSet:
    """The closed body's triangles, for the aerodynamics.

    normals: (n, 3) outward unit normals; areas_m2: (n,) [m^2]; centroids_m: (n, 3) [m, body
    axes]; names: (n,) str, the named surface each triangle belongs to (e.g. "ABD").
    """

    normals: np.ndarray
    areas_m2: np.ndarray
    centroids_m: np.ndarray
    names: np.ndarray

    def __len__(self) -> int:
        return int(self.areas_m2.shape[0])

    def surface_names(self) -> tuple[str, ...]:
        """Distinct surface names, in order of first appearance."""
        _, idx = np.unique(self.names, return_index=True)
        return tuple(str(self.names[i]) for i in np.sort(idx))

    def surface_mask(self, name: str) -> np.ndarray:
        """Boolean mask of the triangles that belong to surface ``name``."""
        mask = self.names == name
        if not mask.any():
            raise InputError(f"no surface named {name!r}; surfaces are {list(self.surface_names())}")
        return mask


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties in body axes.

    mass [kg]; cg [m] (3,); inertia [kg m^2] (3, 3) about the CG, standard tensor
    (off-diagonals are minus the product integrals, so Ixz = +int x z dm = -inertia[0, 2]);
    volume_m3 [m^3]; principal_moments [kg m^2] ascending; principal_axes (3, 3), columns are
    the unit principal axes; source: "trimesh" (uniform density) or "override".
    """

    mass: float
    cg: np.ndarray
    inertia: np.ndarray
    volume_m3: float
    principal_moments: np.ndarray
    principal_axes: np.ndarray
    source: str = "trimesh"

    @property
    def Ixx(self) -> float:  # the textbook names
        return float(self.inertia[0, 0])

    @property
    def Iyy(self) -> float:
        return float(self.inertia[1, 1])

    @property
    def Izz(self) -> float:
        return float(self.inertia[2, 2])

    @property
    def Ixz(self) -> float:
        """Product of inertia +int x z dm [kg m^2] (= -inertia[0, 2])."""
        return float(-self.inertia[0, 2])

    @classmethod
    def from_tensor(cls, mass, cg, inertia, volume_m3, source="trimesh") -> MassProperties:
        inertia = np.asarray(inertia, dtype=float)
        w, v = np.linalg.eigh(0.5 * (inertia + inertia.T))
        return cls(
            mass=float(mass),
            cg=_readonly(np.asarray(cg, dtype=float)),
            inertia=_readonly(inertia),
            volume_m3=float(volume_m3),
            principal_moments=_readonly(w),
            principal_axes=_readonly(v),
            source=source,
        )


@dataclass(frozen=True)
class ControlSurface:
    """A thin, massless flat plate hinged to the body.

    name; vertices_m (k, 3) planar polygon [m, body axes], undeflected; hinge_point_m (3,) a
    point on the hinge line [m]; hinge_axis (3,) unit vector along it; deflection_limits_deg
    (lo, hi) [deg]; channels: mixing gains, surface deflection = sum(gain * channel deflection),
    keys among :data:`CHANNELS`.  A positive surface deflection is a right-hand rotation about
    ``hinge_axis``.  ``normal`` is the plate's undeflected unit normal (right-hand rule over the
    vertex order); ``area_m2`` its area (one side).
    """

    name: str
    vertices_m: np.ndarray
    hinge_point_m: np.ndarray
    hinge_axis: np.ndarray
    deflection_limits_deg: tuple[float, float]
    channels: dict[str, float]
    area_m2: float = field(init=False)
    centroid_m: np.ndarray = field(init=False)
    normal: np.ndarray = field(init=False)

    def __post_init__(self):
        where = f"control surface {self.name!r}"
        verts = check_finite(f"{where} vertices_m", self.vertices_m)
        if verts.ndim != 2 or verts.shape[1] != 3 or verts.shape[0] < 3:
            raise InputError(
                f"{where}: vertices_m must be a list of at least 3 points [x, y, z], got shape {verts.shape}"
            )
        big = float(np.max(np.abs(verts)))
        if big > MAX_COORDINATE_M:  # the same bound as the body's vertices
            raise InputError(f"{where}: a vertex coordinate is {big:.3g} m, beyond the limit {MAX_COORDINATE_M:g} m")
        hp = check_finite(f"{where} hinge_point_m", self.hinge_point_m)
        ax = check_finite(f"{where} hinge_axis", self.hinge_axis)
        if hp.shape != (3,) or ax.shape != (3,):
            raise InputError(f"{where}: hinge_point_m and hinge_axis must be [x, y, z]")
        norm = np.linalg.norm(ax)
        if norm == 0.0:
            raise InputError(f"{where}: hinge_axis is the zero vector")
        ax = ax / norm
        area, centroid, normal, offplane = _polygon_properties(verts)
        size = float(np.ptp(verts, axis=0).max())
        if area <= 1e-12 * max(size, 1e-300) ** 2:
            raise InputError(f"{where}: plate has zero area")
        if offplane > 1e-6 * size:
            raise InputError(f"{where}: vertices are not coplanar (a vertex is {offplane:.3g} m off the plate's plane)")
        if abs(float(ax @ normal)) > 1e-6:
            raise InputError(
                f"{where}: hinge_axis {ax.tolist()} is not in the plate's plane (normal {normal.round(6).tolist()})"
            )
        if abs(float((hp - centroid) @ normal)) > 1e-6 * size:
            raise InputError(f"{where}: hinge_point_m is not in the plate's plane")
        lo, hi = (float(x) for x in check_finite(f"{where} deflection_limits_deg", self.deflection_limits_deg))
        if not lo < hi:
            raise InputError(f"{where}: deflection_limits_deg must be [low, high] with low < high, got [{lo}, {hi}]")
        chans = {}
        for key, gain in dict(self.channels).items():
            if key not in CHANNELS:
                raise InputError(f"{where}: unknown channel {key!r} (channels are {', '.join(CHANNELS)})")
            if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not math.isfinite(gain):
                raise InputError(f"{where}: channel gain {key} must be a finite number, got {gain!r}")
            chans[key] = float(gain)
        object.__setattr__(self, "vertices_m", _readonly(verts))
        object.__setattr__(self, "hinge_point_m", _readonly(hp))
        object.__setattr__(self, "hinge_axis", _readonly(ax))
        object.__setattr__(self, "deflection_limits_deg", (lo, hi))
        object.__setattr__(self, "channels", chans)
        object.__setattr__(self, "area_m2", area)
        object.__setattr__(self, "centroid_m", _readonly(centroid))
        object.__setattr__(self, "normal", _readonly(normal))

    # -- kinematics ---------------------------------------------------------------------

    def surface_deflection_deg(self, **channels_deg) -> np.ndarray:
        """Surface deflection [deg] = sum over channels of gain * channel deflection [deg].

        Keyword names are channels (elevator, aileron, rudder); values broadcast as numpy
        arrays; channels not given count as zero.  The result is not clipped to
        ``deflection_limits_deg`` (see :meth:`within_limits`).
        """
        out = np.zeros(())
        for key, value in channels_deg.items():
            if key not in CHANNELS:
                raise InputError(f"unknown channel {key!r} (channels are {', '.join(CHANNELS)})")
            out = out + self.channels.get(key, 0.0) * np.asarray(value, dtype=float)
        return np.asarray(out, dtype=float)

    def within_limits(self, delta_deg) -> np.ndarray:
        """True where ``delta_deg`` [deg] lies within ``deflection_limits_deg``."""
        d = np.asarray(delta_deg, dtype=float)
        lo, hi = self.deflection_limits_deg
        return (d >= lo) & (d <= hi)

    def deflected_vertices(self, delta_rad) -> np.ndarray:
        """Plate vertices [m] (..., k, 3) rotated about the hinge line by ``delta_rad``."""
        d = np.asarray(delta_rad, dtype=float)[..., None]  # (..., 1) -> broadcast over k
        rel = self.vertices_m - self.hinge_point_m
        return self.hinge_point_m + _rotate(rel, self.hinge_axis, d)

    def faces(self, delta_rad):
        """Both sides of the plate deflected by ``delta_rad`` [rad] (any shape S).

        Returns ``normals`` ``(*S, 2, 3)`` (outward unit normals n and -n of the two sides),
        ``centroids_m`` ``(*S, 2, 3)`` (the plate's area centroid, the same for both sides) and
        ``area_m2`` (float, each side).  Deflection is a right-hand rotation about
        ``hinge_axis`` through ``hinge_point_m``.
        """
        d = check_finite(f"{self.name} delta_rad", delta_rad)
        n = _rotate(self.normal, self.hinge_axis, d)
        c = self.hinge_point_m + _rotate(self.centroid_m - self.hinge_point_m, self.hinge_axis, d)
        normals = np.stack([n, -n], axis=-2)
        centroids = np.stack([c, c], axis=-2)
        return normals, centroids, self.area_m2

    @classmethod
    def fin(
        cls,
        name,
        *,
        root_leading_edge_m,
        root_chord_m,
        tip_chord_m,
        span_m,
        le_sweep_deg=0.0,
        cant_deg=0.0,
        hinge_chord_fraction=0.5,
        deflection_limits_deg=(-20.0, 20.0),
        channels=None,
    ):
        """A trapezoidal all-moving fin hanging below the body (an under-body "rudder").

        root_leading_edge_m: (3,) root leading-edge point [m]; root_chord_m, tip_chord_m [m]
        along -x; span_m [m] along the span direction s = (0, sin cant, cos cant), i.e. straight
        down for cant_deg = 0, canted towards +y (right) for cant_deg > 0 (use cant_deg < 0 on a
        left fin); le_sweep_deg: leading-edge sweep back [deg].  The hinge line runs along s
        through the root chord point ``hinge_chord_fraction`` of the root chord behind the
        leading edge; hinge_axis = s (pointing away from the body).  With s pointing down, a
        positive deflection turns the trailing edge to the left (-y) for a vertical fin.
        Vertices are ordered so that the plate normal points to +y-ish for cant_deg = 0.
        """
        le = check_finite(f"{name} root_leading_edge_m", root_leading_edge_m)
        if le.shape != (3,):
            raise InputError(f"control surface {name!r}: root_leading_edge_m must be [x, y, z]")
        for key, val in (("root_chord_m", root_chord_m), ("span_m", span_m)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise InputError(f"control surface {name!r}: {key} must be a positive number, got {val!r}")
        if not (isinstance(tip_chord_m, (int, float)) and math.isfinite(tip_chord_m) and tip_chord_m >= 0):
            raise InputError(f"control surface {name!r}: tip_chord_m must be >= 0, got {tip_chord_m!r}")
        if not (isinstance(hinge_chord_fraction, (int, float)) and 0.0 <= hinge_chord_fraction <= 1.0):
            raise InputError(
                f"control surface {name!r}: hinge_chord_fraction must be in [0, 1], got {hinge_chord_fraction!r}"
            )
        for key, val in (("le_sweep_deg", le_sweep_deg), ("cant_deg", cant_deg)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and -89.0 < val < 89.0):
                raise InputError(f"control surface {name!r}: {key} must be a number in (-89, 89), got {val!r}")
        c = math.radians(cant_deg)
        s = np.array([0.0, math.sin(c), math.cos(c)])
        xhat = np.array([1.0, 0.0, 0.0])
        tip_le = le + span_m * s - span_m * math.tan(math.radians(le_sweep_deg)) * xhat
        verts = [le, tip_le, tip_le - tip_chord_m * xhat, le - root_chord_m * xhat]
        if tip_chord_m == 0:
            verts = [verts[0], verts[1], verts[3]]
        hinge_point = le - hinge_chord_fraction * root_chord_m * xhat
        return cls(
            name=name,
            vertices_m=np.array(verts),
            hinge_point_m=hinge_point,
            hinge_axis=s,
            deflection_limits_deg=tuple(deflection_limits_deg),
            channels=dict(channels or {}),
        )


# --------------------------------------------------------------------------------------
# mesh and inertia checks
# --------------------------------------------------------------------------------------


def validate_mesh(vertices, faces, what="mesh") -> trimesh.Trimesh:
    """Check a closed triangle mesh and return it as an (unprocessed) ``trimesh.Trimesh``.

    Raises :class:`InputError` naming the first problem found: non-finite vertices, face
    indices out of range, a zero-area or duplicate facet (by index), an open edge (not
    watertight), inconsistent winding, or a non-positive enclosed volume (inward winding).
    """
    v = check_finite(f"{what} vertices", vertices)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
        raise InputError(f"{what}: vertices must be an (n, 3) array, got shape {v.shape}")
    check_body_size(v, what)
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
        raise InputError(f"{what}: faces must be an (m, 3) array of vertex indices, got shape {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise InputError(f"{what}: faces must be integer vertex indices")
    bad = np.flatnonzero((f < 0).any(axis=1) | (f >= len(v)).any(axis=1))
    if bad.size:
        raise InputError(f"{what}: facet {bad[0]} refers to a vertex index outside 0..{len(v) - 1}")
    f = f.astype(np.int64)
    scale = float(np.ptp(v, axis=0).max())
    tri = v[f]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    bad = np.flatnonzero(area <= 1e-12 * scale**2)
    if bad.size:
        raise InputError(f"{what}: facet {bad[0]} has zero area (vertices {f[bad[0]].tolist()})")
    key = np.sort(f, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    dup = np.flatnonzero(counts[inverse] > 1)
    if dup.size:
        i = dup[0]
        j = dup[dup != i][np.flatnonzero(inverse[dup[dup != i]] == inverse[i])[0]]
        raise InputError(f"{what}: facets {min(i, j)} and {max(i, j)} are duplicates (same vertices {key[i].tolist()})")
    # directed edges (a -> b) of every facet: facet k owns rows 3k, 3k+1, 3k+2
    directed = np.stack([f, np.roll(f, -1, axis=1)], axis=-1).reshape(-1, 2)
    undirected = np.sort(directed, axis=1)
    _, inv_u, cnt_u = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    inv_u = inv_u.ravel()
    open_rows = np.flatnonzero(cnt_u[inv_u] != 2)
    if open_rows.size:
        r = open_rows[0]
        raise InputError(
            f"{what} is not watertight: edge {undirected[r].tolist()} of facet {r // 3} is shared by "
            f"{cnt_u[inv_u[r]]} facet(s); a closed body needs exactly 2"
        )
    _, inv_d, cnt_d = np.unique(directed, axis=0, return_inverse=True, return_counts=True)
    inv_d = inv_d.ravel()
    twice = np.flatnonzero(cnt_d[inv_d] > 1)
    if twice.size:
        r = twice[0]
        other = twice[(inv_d[twice] == inv_d[r]) & (twice != r)][0]
        raise InputError(
            f"{what} has inconsistent winding: facets {r // 3} and {other // 3} both run along edge "
            f"{directed[r].tolist()} in the same direction (neighbours must traverse a shared edge oppositely)"
        )
    mesh = trimesh.Trimesh(vertices=v, faces=f, process=False, validate=False)
    volume = float(mesh.volume)
    if not volume > 1e-12 * scale**3:
        raise InputError(
            f"{what} has non-positive volume {volume:.6g} m^3 (facets must be wound counter-clockwise "
            "seen from outside, so that normals point outward)"
        )
    return mesh


def check_inertia(inertia, allow_unphysical=False, what="inertia") -> np.ndarray:
    """Validate a 3x3 inertia tensor [kg m^2] about the CG; return it as a float array.

    It must be finite, symmetric and positive definite (always), and its principal moments
    must satisfy the triangle inequality I1 + I2 >= I3 of any rigid body.  With
    ``allow_unphysical=True`` a broken triangle inequality gives an
    :class:`UnphysicalInertiaWarning` instead of an :class:`InputError`.
    """
    I = check_finite(what, inertia)
    if I.shape != (3, 3):
        raise InputError(f"{what} must be a 3x3 matrix, got shape {I.shape}")
    scale = float(np.max(np.abs(I)))
    if scale == 0.0 or not np.allclose(I, I.T, rtol=0.0, atol=1e-9 * scale):
        i, j = np.unravel_index(np.argmax(np.abs(I - I.T)), I.shape)
        raise InputError(f"{what} must be symmetric: [{i}][{j}] = {I[i, j]} but [{j}][{i}] = {I[j, i]}")
    w = np.linalg.eigvalsh(I)
    if not w[0] > 0.0:
        raise InputError(f"{what} is not positive definite: smallest principal moment {w[0]:.6g} kg m^2")
    slack = w[0] + w[1] - w[2]
    if slack < -1e-9 * w[2]:
        d = np.diag(I)
        names = ("Ix", "Iy", "Iz")
        k = int(np.argmax(d))
        others = [names[m] for m in range(3) if m != k]
        msg = (
            f"{what} breaks the triangle inequality of a rigid body: principal moments "
            f"I1 + I2 = {w[0]:.4f} + {w[1]:.4f} = {w[0] + w[1]:.4f} < I3 = {w[2]:.4f} kg m^2 "
            f"(on the diagonal {others[0]} + {others[1]} = {d.sum() - d[k]:.4f} < {names[k]} = {d[k]:.4f}); "
            "no mass distribution has such an inertia"
        )
        if not allow_unphysical:
            raise InputError(msg + " (set mass_properties.allow_unphysical = true to accept it anyway)")
        warnings.warn(msg + "; accepted because allow_unphysical = true", UnphysicalInertiaWarning, stacklevel=3)
    return I


# --------------------------------------------------------------------------------------
# TOML reading helpers: strict about keys and types
# --------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------
# the vehicle
# --------------------------------------------------------------------------------------


class Vehicle:
    """A closed faceted body plus thin control surfaces, in body axes (x fwd, y right, z down).

    Attributes: name; vertices_m (n, 3) [m]; faces (m, 3) int, outward winding; facets
    (:class:`FacetSet`); control_surfaces (tuple of :class:`ControlSurface`); density_kg_m3;
    s_ref_m2, b_ref_m, c_ref_m (aerodynamic reference area, span and chord; the moment
    reference point is the CG); sas (dict of gains, see :data:`SAS_KEYS`); source (the file
    it came from, or None); description.
    """

    # set by __init__ (checked > 0, defaults from the planform)
    s_ref_m2: float  #: aerodynamic reference area [m^2]
    b_ref_m: float  #: reference span [m]
    c_ref_m: float  #: reference chord [m]

    def __init__(
        self,
        name,
        vertices_m,
        faces,
        *,
        face_names=None,
        control_surfaces=(),
        density_kg_m3=2000.0,
        s_ref_m2=None,
        b_ref_m=None,
        c_ref_m=None,
        sas=None,
        mass_kg=None,
        cg_m=None,
        inertia_kg_m2=None,
        allow_unphysical=False,
        source=None,
        description="",
    ):
        if not isinstance(name, str) or not name:
            raise InputError(f"vehicle name must be a non-empty string, got {name!r}")
        self.name = name
        self.description = description
        self.source = source
        where = f"vehicle {name!r}"
        dens = float(check_finite(f"{where} density_kg_m3", density_kg_m3))
        if not dens > 0:
            raise InputError(f"{where}: density_kg_m3 must be > 0, got {dens!r}")
        self.density_kg_m3 = _check_in(where, "density_kg_m3", dens, *DENSITY_RANGE_KG_M3)
        self._mesh = validate_mesh(vertices_m, faces, what=f"{where} body")
        self.vertices_m = _readonly(self._mesh.vertices)
        self.faces = _readonly(self._mesh.faces)
        n = len(self.faces)
        if face_names is None:
            face_names = [f"T{i}" for i in range(n)]
        face_names = np.asarray(face_names, dtype=str)
        if face_names.shape != (n,):
            raise InputError(f"{where}: face_names must give one name per facet ({n}), got {face_names.shape}")
        self.facets = FacetSet(
            normals=_readonly(self._mesh.face_normals),
            areas_m2=_readonly(self._mesh.area_faces),
            centroids_m=_readonly(self._mesh.triangles_center),
            names=_readonly(face_names),
        )
        cs = tuple(control_surfaces)
        for c in cs:
            if not isinstance(c, ControlSurface):
                raise InputError(f"{where}: control_surfaces must be ControlSurface objects, got {type(c).__name__}")
        names = [c.name for c in cs]
        if len(set(names)) != len(names):
            dup = next(x for x in names if names.count(x) > 1)
            raise InputError(f"{where}: two control surfaces are named {dup!r}")
        self.control_surfaces = cs
        ext = np.ptp(self.vertices_m, axis=0)
        defaults = {
            "s_ref_m2": self.planform_area_m2(),
            "b_ref_m": float(ext[1]),
            "c_ref_m": float(ext[0]),
        }
        for key, val in (("s_ref_m2", s_ref_m2), ("b_ref_m", b_ref_m), ("c_ref_m", c_ref_m)):
            val = defaults[key] if val is None else float(check_finite(f"{where} {key}", val))
            if not val > 0:
                raise InputError(f"{where}: {key} must be > 0, got {val!r}")
            setattr(self, key, _check_in(where, key, val, *REFERENCE_RANGE[key]))
        self.sas = dict(sas or {})
        self._allow_unphysical = bool(allow_unphysical)
        self._override = {"mass_kg": mass_kg, "cg_m": cg_m, "inertia_kg_m2": inertia_kg_m2}
        if mass_kg is not None:
            m = float(check_finite(f"{where} mass_kg", mass_kg))
            if not m > 0:
                raise InputError(f"{where}: mass_kg must be > 0, got {m!r}")
        if cg_m is not None and check_finite(f"{where} cg_m", cg_m).shape != (3,):
            raise InputError(f"{where}: cg_m must be [x, y, z]")
        if inertia_kg_m2 is not None:
            check_inertia(inertia_kg_m2, allow_unphysical=allow_unphysical, what=f"{where} inertia_kg_m2")
        self._mass_properties = None

    def __repr__(self):
        return f"Vehicle({self.name!r}, {len(self.faces)} facets, {len(self.control_surfaces)} control surfaces)"

    # -- geometry -----------------------------------------------------------------------

    @property
    def mesh(self) -> trimesh.Trimesh:
        """The closed body as a ``trimesh.Trimesh`` (a copy, with this vehicle's density)."""
        m = self._mesh.copy()
        m.density = self.density_kg_m3
        return m

    def planform_area_m2(self) -> float:
        """Area [m^2] of the body's projection on the body x-y plane (half the sum of |n_z| A)."""
        return float(0.5 * np.sum(np.abs(self._mesh.face_normals[:, 2]) * self._mesh.area_faces))

    def surface_names(self) -> tuple[str, ...]:
        return self.facets.surface_names()

    def control_surface(self, name) -> ControlSurface:
        for c in self.control_surfaces:
            if c.name == name:
                return c
        raise InputError(
            f"vehicle {self.name!r} has no control surface {name!r}; it has {[c.name for c in self.control_surfaces]}"
        )

    # -- mass properties ----------------------------------------------------------------

    def mass_properties(self) -> MassProperties:
        """Mass [kg], CG [m], inertia about the CG [kg m^2] (standard tensor), volume [m^3].

        Uniform density over the closed body via trimesh, with any of mass_kg, cg_m,
        inertia_kg_m2 replaced by the vehicle file's override.  Control surfaces are massless.
        """
        if self._mass_properties is None:
            m = self.mesh
            mass, cg, inertia = float(m.mass), np.asarray(m.center_mass, float), np.asarray(m.moment_inertia, float)
            source = "trimesh"
            ov = self._override
            if any(v is not None for v in ov.values()):
                source = "override"
                if ov["mass_kg"] is not None:
                    mass = float(ov["mass_kg"])
                if ov["cg_m"] is not None:
                    cg = np.asarray(ov["cg_m"], float)
                if ov["inertia_kg_m2"] is not None:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", UnphysicalInertiaWarning)  # warned at load time
                        inertia = check_inertia(ov["inertia_kg_m2"], allow_unphysical=self._allow_unphysical)
            self._mass_properties = MassProperties.from_tensor(mass, cg, inertia, float(m.volume), source=source)
        return self._mass_properties

    # -- constructors -------------------------------------------------------------------

    @classmethod
    def from_mesh(cls, mesh_or_path, density=2000.0, name=None, s_ref=None, b_ref=None, c_ref=None) -> Vehicle:
        """A vehicle from any mesh trimesh reads (STL, OBJ, PLY, ...) or a ``trimesh.Trimesh``.

        Coordinates must already be body axes in metres.  Coplanar neighbouring triangles are
        named ``S0, S1, ...`` (one name per flat surface), lone triangles ``T<index>``.
        Reference values default to the planform area [m^2], the y extent [m] and the x extent
        [m].  No control surfaces.
        """
        if isinstance(mesh_or_path, trimesh.Trimesh):
            mesh = mesh_or_path
            name = name or "mesh"
            source = None
        else:
            path = Path(mesh_or_path)
            if not path.is_file():
                raise InputError(f"mesh file {str(path)!r} does not exist")
            try:
                loaded = trimesh.load(str(path), force="mesh", process=True)
            except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds
                raise InputError(f"{path}: trimesh cannot read it as a mesh: {exc}") from None
            if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
                raise InputError(f"{path}: no triangles found")
            mesh = loaded
            name = name or path.stem
            source = str(path)
        faces = np.asarray(mesh.faces)
        labels = np.array([f"T{i}" for i in range(len(faces))], dtype=object)
        try:
            groups = mesh.facets
        except Exception:  # noqa: BLE001 - only a naming convenience
            groups = []
        for k, g in enumerate(groups):
            labels[np.asarray(g)] = f"S{k}"
        return cls(
            name,
            np.asarray(mesh.vertices),
            faces,
            face_names=labels.astype(str),
            density_kg_m3=density,
            s_ref_m2=s_ref,
            b_ref_m=b_ref,
            c_ref_m=c_ref,
            source=source,
        )

    @classmethod
    def from_toml(cls, path) -> Vehicle:
        """Read a vehicle file (format in the module docstring); strict about keys and types."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"vehicle file {str(path)!r} does not exist")
        top = Table(read_toml_extends(path), "", str(path))
        name = top.get("name", str)
        description = top.get("description", str, "")
        density = top.get("density_kg_m3", float, positive=True)

        ref = top.sub("reference")
        s_ref = ref.get("s_ref_m2", float, positive=True)
        b_ref = ref.get("b_ref_m", float, positive=True)
        c_ref = ref.get("c_ref_m", float, positive=True)
        ref.finish()

        body = top.sub("body")
        vtab = body.sub("vertices_m")
        vnames = list(vtab.data)
        if len(vnames) < 4:
            raise InputError(f"{path}: body.vertices_m needs at least 4 named vertices")
        verts = check_body_size(np.array([vtab.vector(k) for k in vnames]), f"{path}: body")
        vtab.finish()
        index = {k: i for i, k in enumerate(vnames)}
        stab = body.sub("surfaces")
        faces, face_names = [], []
        for sname in list(stab.data):
            ring = stab.get(sname, list)
            key = stab.key(sname)
            if len(ring) < 3 or not all(isinstance(x, str) for x in ring):
                raise InputError(f"{path}: {key} must list at least 3 vertex names, got {ring!r}")
            for x in ring:
                if x not in index:
                    raise InputError(f"{path}: {key} names vertex {x!r}, which is not in body.vertices_m")
            if len(set(ring)) != len(ring):
                raise InputError(f"{path}: {key} repeats a vertex: {ring!r}")
            pts = verts[[index[x] for x in ring]]
            area, _, _, offplane = _polygon_properties(pts)
            size = float(np.ptp(verts, axis=0).max())
            if area <= 1e-12 * size**2:
                raise InputError(f"{path}: {key} has zero area")
            if offplane > 1e-6 * size:
                raise InputError(f"{path}: {key} is not planar (a vertex is {offplane:.3g} m off its plane)")
            ids = [index[x] for x in ring]
            for j in range(1, len(ids) - 1):  # fan triangulation keeps the winding
                faces.append([ids[0], ids[j], ids[j + 1]])
                face_names.append(sname)
        stab.finish()
        body.finish()

        surfaces = []
        cs_list = top.get("control_surface", list, [])
        for i, item in enumerate(cs_list):
            surfaces.append(_control_surface_from_table(Table(item, f"control_surface[{i}]", str(path))))

        mp = top.sub("mass_properties", None)
        overrides: dict[str, object] = {"mass_kg": None, "cg_m": None, "inertia_kg_m2": None}
        allow = False
        if mp is not None:
            overrides["mass_kg"] = mp.get("mass_kg", float, None, positive=True)
            overrides["cg_m"] = mp.vector("cg_m", 3, None)
            inertia = mp.get("inertia_kg_m2", list, None)
            if inertia is not None:
                if len(inertia) != 3 or not all(isinstance(r, list) and len(r) == 3 for r in inertia):
                    raise InputError(f"{path}: mass_properties.inertia_kg_m2 must be a 3x3 array of numbers")
                if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for r in inertia for x in r):
                    raise InputError(f"{path}: mass_properties.inertia_kg_m2 must contain numbers only")
                overrides["inertia_kg_m2"] = np.array(inertia, dtype=float)
            allow = mp.get("allow_unphysical", bool, False)
            mp.get("source", str, "")
            mp.finish()

        sas = {}
        st = top.sub("sas", None)
        if st is not None:
            for k in list(st.data):
                if k not in SAS_KEYS:
                    raise InputError(f"{path}: unknown key {st.key(k)!r} (known: {', '.join(SAS_KEYS)})")
                if k.endswith("_enabled") and isinstance(st.data[k], bool):
                    sas[k] = float(st.get(k, bool))
                else:
                    sas[k] = st.get(k, float)
            st.finish()
        top.finish()
        try:
            return cls(
                name,
                verts,
                np.array(faces, dtype=np.int64),
                face_names=face_names,
                control_surfaces=surfaces,
                density_kg_m3=density,
                s_ref_m2=s_ref,
                b_ref_m=b_ref,
                c_ref_m=c_ref,
                sas=sas,
                allow_unphysical=allow,
                source=str(path),
                description=description,
                **overrides,
            )
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None


_FIN_KEYS = (
    "root_leading_edge_m",
    "root_chord_m",
    "tip_chord_m",
    "span_m",
    "le_sweep_deg",
    "cant_deg",
    "hinge_chord_fraction",
)


def _control_surface_from_table(t: Table) -> ControlSurface:
    name = t.get("name", str)
    shape = t.get("shape", str)
    limits = t.vector("deflection_limits_deg", 2)
    ch = t.sub("channels")
    channels = {}
    for k in list(ch.data):
        if k not in CHANNELS:
            raise InputError(f"{t.source}: unknown channel {ch.key(k)!r} (channels are {', '.join(CHANNELS)})")
        channels[k] = ch.get(k, float)
    ch.finish()
    if shape == "fin":
        kw = {"root_leading_edge_m": t.vector("root_leading_edge_m")}
        for k in _FIN_KEYS[1:]:
            kw[k] = t.get(k, float)
        t.finish()
        try:
            return ControlSurface.fin(name, deflection_limits_deg=tuple(limits), channels=channels, **kw)
        except InputError as exc:
            raise InputError(f"{t.source}: {t.where}: {exc}") from None
    if shape == "polygon":
        verts = t.get("vertices_m", list)
        if len(verts) < 3 or not all(isinstance(p, list) and len(p) == 3 for p in verts):
            raise InputError(f"{t.source}: {t.key('vertices_m')} must be a list of at least 3 [x, y, z] points")
        hp = t.vector("hinge_point_m")
        ax = t.vector("hinge_axis")
        t.finish()
        try:
            return ControlSurface(
                name=name,
                vertices_m=np.array(verts, dtype=float),
                hinge_point_m=hp,
                hinge_axis=ax,
                deflection_limits_deg=tuple(limits),
                channels=channels,
            )
        except InputError as exc:
            raise InputError(f"{t.source}: {t.where}: {exc}") from None
    raise InputError(f'{t.source}: {t.key("shape")} must be "fin" or "polygon", got {shape!r}')


# --------------------------------------------------------------------------------------
# shipped vehicles and the paper's numbers
# --------------------------------------------------------------------------------------


def available_vehicles() -> tuple[str, ...]:
    """Names of the vehicle files shipped in ``data/vehicles``."""
    return tuple(sorted(p.stem for p in data_path("vehicles").glob("*.toml")))


def default_vehicle() -> Vehicle:
    """The reconstructed HTV-2-like tetrahedron of Wei & Huang (``data/vehicles/htv2_like.toml``)."""
    return Vehicle.from_toml(data_path("vehicles", f"{DEFAULT_VEHICLE}.toml"))


def load_vehicle(name_or_path) -> Vehicle:
    """A vehicle by shipped name (e.g. ``"htv2_like"``) or by path to a ``.toml`` or mesh file."""
    if isinstance(name_or_path, Vehicle):
        return name_or_path
    if isinstance(name_or_path, trimesh.Trimesh):
        return Vehicle.from_mesh(name_or_path)
    text = str(name_or_path)
    path = Path(text)
    if path.is_file():
        return Vehicle.from_toml(path) if path.suffix.lower() == ".toml" else Vehicle.from_mesh(path)
    shipped = data_path("vehicles", f"{text}.toml")
    if path.suffix == "" and shipped.is_file():
        return Vehicle.from_toml(shipped)
    raise InputError(
        f"no vehicle {text!r}: not a file, and not a shipped vehicle name ({', '.join(available_vehicles())})"
    )
