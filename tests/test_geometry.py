"""Tests of hsv_jsbsim.vehicle.geometry against closed forms, the paper's numbers and each bad input.

Oracles (independent of trimesh and of the code under test):
* F. Tonon, "Explicit exact formulas for the 3-D tetrahedron inertia tensor in terms of its
  vertex coordinates", J. Math. Stat. 1(1), 8-11 (2004), transcribed term by term below;
* the regular tetrahedron, I = m a^2 / 20 about any centroidal axis (checks the transcription);
* the rectangular box, I = m (b^2 + c^2) / 12 etc., rotated: R diag(...) R^T;
* Wei & Huang's published Ix, Iz, |Ixz| for the default vehicle;
* scipy's Rotation for the hinge kinematics; a linear plate model for the channel signs.
"""

from __future__ import annotations

import itertools
import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hsv_jsbsim import cli
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.vehicle.geometry import (
    ControlSurface,
    UnphysicalInertiaWarning,
    Vehicle,
    check_inertia,
    default_vehicle,
    load_vehicle,
)

VEHICLES = Path(__file__).resolve().parents[1] / "data" / "vehicles"
DEFAULT_TOML = VEHICLES / "htv2_like.toml"

# The paper's published values (Wei & Huang, inertia matrix), kg m^2.
PAPER_IX, PAPER_IZ, PAPER_IXZ_ABS, PAPER_IY = 24.8675, 395.1200, 2.1002, 548.5759

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------------------------------
# independent closed forms
# ------------------------------------------------------------------------------------------


def tonon_tetrahedron(vertices, density):
    """Mass, centroid and inertia tensor about the centroid (Tonon 2004, eqs. for a, b, c, a', b', c')."""
    v = np.asarray(vertices, dtype=float)
    g = v.mean(axis=0)
    p = v - g  # Tonon's formulas with the centroid as origin
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    det_j = abs(np.linalg.det(np.array([v[1] - v[0], v[2] - v[0], v[3] - v[0]])))
    mu = density

    def sq(u):  # u1^2 + u1u2 + u2^2 + ... + u4^2: all products u_i u_j with i <= j
        return sum(u[i] * u[j] for i, j in itertools.combinations_with_replacement(range(4), 2))

    def prod(u, w):  # 2 u1 w1 + u2 w1 + ... : sum_i sum_j u_i w_j + sum_i u_i w_i
        return sum(u[i] * w[j] * (2 if i == j else 1) for i in range(4) for j in range(4))

    a = mu * det_j * (sq(y) + sq(z)) / 60.0
    b = mu * det_j * (sq(x) + sq(z)) / 60.0
    c = mu * det_j * (sq(x) + sq(y)) / 60.0
    a_ = mu * det_j * prod(y, z) / 120.0  # int y z dm
    b_ = mu * det_j * prod(x, z) / 120.0  # int x z dm
    c_ = mu * det_j * prod(x, y) / 120.0  # int x y dm
    # each product placed by its definition, I[0, 1] = -int x y dm, I[0, 2] = -int x z dm, ...
    # (the matrix as printed in Tonon's paper lists b' and c' the other way round)
    inertia = np.array([[a, -c_, -b_], [-c_, b, -a_], [-b_, -a_, c]])
    return mu * det_j / 6.0, g, inertia


def outward_tetra_faces(v):
    """Faces of tetrahedron v (4, 3), each wound so that its normal points away from the centroid."""
    g = v.mean(axis=0)
    faces = []
    for f in ([0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]):
        n = np.cross(v[f[1]] - v[f[0]], v[f[2]] - v[f[0]])
        faces.append(f if n @ (v[f].mean(axis=0) - g) > 0 else [f[0], f[2], f[1]])
    return np.array(faces)


def box_vehicle(extents, rotation=None, translation=(0, 0, 0), density=1000.0):
    tf = np.eye(4)
    tf[:3, :3] = np.eye(3) if rotation is None else rotation
    tf[:3, 3] = translation
    mesh = trimesh.creation.box(extents=extents, transform=tf)
    return Vehicle.from_mesh(mesh, density=density)


def box_inertia(extents, mass):
    a, b, c = extents
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def assert_tensor_close(actual, expected, rel=1e-9):
    scale = np.abs(expected).max()
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rel * scale)


# ------------------------------------------------------------------------------------------
# mass properties
# ------------------------------------------------------------------------------------------


def test_tonon_transcription_regular_tetrahedron():
    """The transcribed formulas give m a^2 / 20 about every centroidal axis for a regular one."""
    a = 1.7
    v = a / np.sqrt(8.0) * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    m, _, inertia = tonon_tetrahedron(v, 3.0)
    assert m == pytest.approx(3.0 * a**3 / (6 * np.sqrt(2)), rel=1e-12)
    assert_tensor_close(inertia, m * a * a / 20 * np.eye(3), rel=1e-12)


def test_tonon_transcription_products():
    """Unit corner tetrahedron: int x y dV about the origin is 1/120, so about the centroid
    (1/4, 1/4, 1/4) it is 1/120 - (1/6)(1/16) = -1/480 (and the same for x z, y z)."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    _, _, inertia = tonon_tetrahedron(v, 1.0)
    off = inertia[~np.eye(3, dtype=bool)]
    np.testing.assert_allclose(off, 1.0 / 480.0, rtol=1e-12)  # minus (-1/480)
    # int x^2 dV about the origin is 1/60: Ixx = 2 (1/60 - (1/6)(1/16)) = 1/80
    np.testing.assert_allclose(np.diag(inertia), 1.0 / 80.0, rtol=1e-12)


tetra_points = st.lists(
    st.tuples(*[st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)] * 3), min_size=4, max_size=4
)


@FAST
@given(points=tetra_points, density=st.floats(100.0, 10000.0))
def test_random_tetrahedra_match_tonon(points, density):
    v = np.array(points)
    edges = np.linalg.norm(v[:, None] - v[None], axis=-1)[np.triu_indices(4, 1)]
    volume = abs(np.linalg.det(v[1:] - v[0])) / 6
    # well-shaped only: volume not tiny against the longest edge (avoids round-off cancellations)
    assume(edges.min() > 0.05 and volume > 1e-3 * edges.max() ** 3)
    veh = Vehicle.from_mesh(trimesh.Trimesh(v, outward_tetra_faces(v), process=False), density=density)
    mp = veh.mass_properties()
    m, g, inertia = tonon_tetrahedron(v, density)
    assert mp.mass == pytest.approx(m, rel=1e-9)
    np.testing.assert_allclose(mp.cg, g, rtol=0, atol=1e-9 * edges.max())
    assert_tensor_close(mp.inertia, inertia, rel=1e-8)
    # sign convention: the off-diagonal is minus the product integral, Ixz = +int x z dm
    assert mp.Ixz == pytest.approx(-inertia[0, 2], abs=1e-8 * np.abs(inertia).max())


def _shifted(mass, centroid, inertia_c, origin):
    """Parallel-axis theorem: the tensor about ``origin`` from the one about the centroid."""
    d = np.asarray(centroid) - origin
    return inertia_c + mass * (d @ d * np.eye(3) - np.outer(d, d))


@FAST
@given(
    points=st.lists(st.tuples(*[st.floats(-2.0, 2.0)] * 3), min_size=6, max_size=16),
    density=st.floats(100.0, 5000.0),
)
def test_random_convex_polyhedra_match_tonon_sum(points, density):
    """Convex hulls of random points against a sum of Tonon tetrahedra (apex at an inner point)."""
    pts = np.array(points)
    # trimesh divides by a zero volume for flat hulls (rejected just below): no warnings for them
    with np.errstate(invalid="ignore", divide="ignore"):
        try:
            hull = trimesh.convex.convex_hull(pts)
        except Exception:  # noqa: BLE001 - degenerate (coplanar) point sets: qhull refuses, in its own error types
            assume(False)
        assume(hull.volume > 0.05 and len(hull.faces) >= 4)
        # qhull can return an open hull for nearly coincident points (found by hypothesis):
        # the vehicle rightly refuses it, and it is no test of the mass properties
        assume(hull.is_watertight)
    v, f = np.array(hull.vertices), np.array(hull.faces)
    assume(hull.area_faces.min() > 1e-6)
    apex = v.mean(axis=0)
    total_m, total_first, total_I = 0.0, np.zeros(3), np.zeros((3, 3))
    for tri in v[f]:
        m, g, ic = tonon_tetrahedron(np.vstack([apex, tri]), density)
        total_m += m
        total_first += m * g
        total_I += _shifted(m, g, ic, np.zeros(3))
    cg = total_first / total_m
    expected = total_I - total_m * (cg @ cg * np.eye(3) - np.outer(cg, cg))
    mp = Vehicle.from_mesh(trimesh.Trimesh(v, f, process=False), density=density).mass_properties()
    assert mp.mass == pytest.approx(total_m, rel=1e-9)
    np.testing.assert_allclose(mp.cg, cg, atol=1e-9)
    assert_tensor_close(mp.inertia, expected, rel=1e-8)


@FAST
@given(
    extents=st.tuples(*[st.floats(0.1, 5.0)] * 3),
    quat=st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1),
    translation=st.tuples(*[st.floats(-10.0, 10.0)] * 3),
    density=st.floats(10.0, 8000.0),
)
def test_random_rotated_boxes(extents, quat, translation, density):
    R = Rotation.from_quat(quat).as_matrix()
    mp = box_vehicle(extents, R, translation, density).mass_properties()
    mass = density * np.prod(extents)
    assert mp.mass == pytest.approx(mass, rel=1e-9)
    assert mp.volume_m3 == pytest.approx(np.prod(extents), rel=1e-9)
    np.testing.assert_allclose(mp.cg, translation, rtol=0, atol=1e-9 * (1 + max(extents)))
    assert_tensor_close(mp.inertia, R @ box_inertia(extents, mass) @ R.T)
    np.testing.assert_allclose(mp.principal_moments, np.sort(np.diag(box_inertia(extents, mass))), rtol=1e-9)


@FAST
@given(quat=st.tuples(*[st.floats(-1.0, 1.0)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_principal_moments_invariant_under_rotation(quat):
    base = default_vehicle()
    R = Rotation.from_quat(quat).as_matrix()
    mesh = base.mesh
    mesh.apply_transform(np.block([[R, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))
    turned = Vehicle.from_mesh(mesh, density=base.density_kg_m3).mass_properties()
    ref = base.mass_properties()
    np.testing.assert_allclose(turned.principal_moments, ref.principal_moments, rtol=1e-9)
    assert_tensor_close(turned.inertia, R @ ref.inertia @ R.T)
    np.testing.assert_allclose(turned.cg, R @ ref.cg, atol=1e-9)


def test_default_vehicle_matches_paper_inertia():
    v = default_vehicle()
    mp = v.mass_properties()
    assert v.density_kg_m3 == 2000.0
    assert mp.Ixx == pytest.approx(PAPER_IX, rel=1e-3)
    assert mp.Izz == pytest.approx(PAPER_IZ, rel=1e-3)
    assert abs(mp.Ixz) == pytest.approx(PAPER_IXZ_ABS, rel=1e-3)
    # our sign: the standard-tensor entry is negative, as the paper's upper-right entry
    assert mp.inertia[0, 2] < 0 and mp.inertia[2, 0] < 0
    # a real body: the triangle inequality holds, unlike the paper's Iy
    assert mp.Ixx + mp.Izz >= mp.Iyy
    assert PAPER_IX + PAPER_IZ < PAPER_IY
    # DESIGN.md: about 731 kg, length about 3.73 m, half-span about 0.43 m
    assert mp.mass == pytest.approx(731.0, rel=2e-3)
    ext = np.ptp(v.vertices_m, axis=0)
    assert ext[0] == pytest.approx(3.73, abs=0.01) and ext[1] / 2 == pytest.approx(0.43, abs=0.01)


def test_default_vehicle_shape_is_the_papers():
    v = default_vehicle()
    f = v.facets
    assert sorted(f.surface_names()) == ["ABC", "ABD", "ACD", "BCD"]
    assert len(f) == 4
    np.testing.assert_allclose(np.linalg.norm(f.normals, axis=1), 1.0)
    # nose A is the vertex with the largest x; BCD is the aft base (normal -x)
    base = f.normals[f.surface_mask("BCD")][0]
    np.testing.assert_allclose(base, [-1, 0, 0], atol=1e-12)
    # ABD and ACD are the lateral surfaces, mirror images (left y < 0, right y > 0)
    nl, nr = f.normals[f.surface_mask("ABD")][0], f.normals[f.surface_mask("ACD")][0]
    assert nl[1] < -0.5 and nr[1] > 0.5
    np.testing.assert_allclose(nl * [1, -1, 1], nr, atol=1e-12)
    # outward normals: sum of area-weighted normals of a closed body is zero
    np.testing.assert_allclose((f.areas_m2[:, None] * f.normals).sum(axis=0), 0.0, atol=1e-12)
    # four massless rudders, none inside the body: the part of each (convex, flat) fin ahead of
    # the base plane x = x_base lies on or below the plane of the lower surface ABC (its outward
    # normal points down); clipping a convex polygon by x >= x_base keeps it convex, so checking
    # the clipped polygon's vertices (the original ones ahead of the base and the edges' crossings
    # of the base plane) checks every point of it
    assert len(v.control_surfaces) == 4
    n_abc = f.normals[f.surface_mask("ABC")][0]
    assert n_abc[2] > 0.99
    x_base = v.vertices_m[:, 0].min()
    for c in v.control_surfaces:
        P = np.asarray(c.vertices_m)
        pts = [p for p in P if p[0] >= x_base]
        for a, b in zip(P, np.roll(P, -1, axis=0), strict=True):
            if (a[0] - x_base) * (b[0] - x_base) < 0:
                pts.append(a + (x_base - a[0]) / (b[0] - a[0]) * (b - a))
        assert pts, c.name
        assert np.all((np.array(pts) - v.vertices_m[0]) @ n_abc >= -1e-9), c.name
    assert v.s_ref_m2 > 0 and v.b_ref_m > 0 and v.c_ref_m > 0
    # the scheduled SAS (issue 14): LQR lateral law and scheduled pitch gains, the 0.1 loops off
    assert v.sas["lqr_schedule_enabled"] == 1.0 and v.sas["pitch_schedule_enabled"] == 1.0
    assert v.sas["roll_hold_enabled"] == 0.0


def test_paper_preset_needs_allow_unphysical_and_warns(tmp_path):
    with pytest.warns(UnphysicalInertiaWarning, match=r"triangle inequality.*Ix \+ Iz = 419.9875 < Iy = 548.5759"):
        v = load_vehicle("htv2_paper_inertia")
    mp = v.mass_properties()
    assert mp.Iyy == PAPER_IY and mp.Ixx == PAPER_IX and mp.Izz == PAPER_IZ
    assert mp.inertia[0, 2] == -PAPER_IXZ_ABS
    # the same without the permission is refused, naming the inequality and the key
    text = (VEHICLES / "htv2_paper_inertia.toml").read_text()
    text = text.replace('extends = "htv2_like.toml"', f'extends = "{DEFAULT_TOML.as_posix()}"')
    bad = tmp_path / "paper.toml"
    bad.write_text(text.replace("allow_unphysical = true", "allow_unphysical = false"))
    with pytest.raises(InputError, match=r"triangle inequality.*allow_unphysical"):
        Vehicle.from_toml(bad)


# ------------------------------------------------------------------------------------------
# control surfaces
# ------------------------------------------------------------------------------------------


def test_faces_vectorised_and_rotate_by_right_hand_rule():
    v = default_vehicle()
    rng = np.random.default_rng(1)
    delta = rng.uniform(-0.4, 0.4, size=(5, 3))
    for c in v.control_surfaces:
        normals, centroids, area = c.faces(delta)
        assert normals.shape == (5, 3, 2, 3) and centroids.shape == (5, 3, 2, 3)
        assert area == pytest.approx(c.area_m2)
        np.testing.assert_allclose(normals[..., 0, :], -normals[..., 1, :])
        np.testing.assert_allclose(np.linalg.norm(normals, axis=-1), 1.0)
        rot = Rotation.from_rotvec(delta.reshape(-1, 1) * c.hinge_axis)  # scipy: right-hand rule
        np.testing.assert_allclose(normals[..., 0, :].reshape(-1, 3), rot.apply(np.array(c.normal)), atol=1e-12)
        expect_c = c.hinge_point_m + rot.apply(np.array(c.centroid_m - c.hinge_point_m))
        np.testing.assert_allclose(centroids[..., 0, :].reshape(-1, 3), expect_c, atol=1e-12)
        n0, c0, _ = c.faces(0.0)
        np.testing.assert_allclose(n0[0], c.normal)
        np.testing.assert_allclose(c0[0], c.centroid_m)


def test_vertical_fin_positive_deflection_turns_trailing_edge_left():
    fin = ControlSurface.fin("f", root_leading_edge_m=[0, 0, 0], root_chord_m=1.0, tip_chord_m=1.0, span_m=1.0)
    te = fin.deflected_vertices(np.radians(10.0))[..., -1, :]  # root trailing edge
    assert te[1] < 0
    assert fin.area_m2 == pytest.approx(1.0)


def _linear_plate_moments(vehicle, beta_rad=0.0, include_body=True, **channels_deg):
    """Force and moment about the CG, per unit k, when the pressure change on every face is
    k * (incidence change) (a linear, supersonic-like plate model), air moving along -x."""
    u = -np.array([1.0 * np.cos(beta_rad), np.sin(beta_rad), 0.0])
    cg = vehicle.mass_properties().cg
    force, moment = np.zeros(3), np.zeros(3)
    pieces = []
    if include_body:
        pieces.append((vehicle.facets.normals, vehicle.facets.centroids_m, vehicle.facets.areas_m2))
    for c in vehicle.control_surfaces:
        n, ctr, a = c.faces(np.radians(c.surface_deflection_deg(**channels_deg)))
        pieces.append((n, ctr, np.full(2, a)))
    for n, ctr, a in pieces:
        incidence = -(n @ u)
        f = -(incidence * a)[:, None] * n
        force += f.sum(axis=0)
        moment += np.cross(ctr - cg, f).sum(axis=0)
    return force, moment


def test_channel_sign_conventions_of_default_vehicle():
    """+elevator nose down, +aileron right wing down, +rudder nose left (JSBSim conventions)."""
    v = default_vehicle()
    _, m0 = _linear_plate_moments(v, include_body=False)
    _, me = _linear_plate_moments(v, include_body=False, elevator=2.0)
    _, ma = _linear_plate_moments(v, include_body=False, aileron=2.0)
    _, mr = _linear_plate_moments(v, include_body=False, rudder=2.0)
    np.testing.assert_allclose(m0, 0.0, atol=1e-12)
    assert me[1] < 0 and abs(me[0]) < 1e-9 and abs(me[2]) < 1e-9  # elevator: pure pitch
    assert ma[0] > 0
    assert mr[2] < 0
    # a weathercock-stable layout in the same model: dN/dbeta > 0, though the body alone is not
    eps = 1e-4
    n_beta = (_linear_plate_moments(v, eps)[1][2] - _linear_plate_moments(v, -eps)[1][2]) / (2 * eps)
    body = Vehicle(v.name, v.vertices_m, v.faces, density_kg_m3=v.density_kg_m3)
    nb_body = (_linear_plate_moments(body, eps)[1][2] - _linear_plate_moments(body, -eps)[1][2]) / (2 * eps)
    assert nb_body < 0 < n_beta


def test_surface_deflection_mixing():
    c = default_vehicle().control_surface("rudder_right_pitch")
    d = c.surface_deflection_deg(elevator=np.array([1.0, 2.0]), aileron=np.array([[3.0], [4.0]]))
    np.testing.assert_allclose(
        d, c.channels["elevator"] * np.array([1.0, 2.0]) + c.channels["aileron"] * np.array([[3.0], [4.0]])
    )
    with pytest.raises(InputError, match="unknown channel 'flaps'"):
        c.surface_deflection_deg(flaps=1.0)
    assert c.within_limits([0.0, 30.0]).tolist() == [True, False]


# ------------------------------------------------------------------------------------------
# meshes from files, loading by name
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply"])
def test_from_mesh_file(tmp_path, suffix):
    extents = (2.0, 1.0, 0.5)
    path = tmp_path / f"box.{suffix}"
    trimesh.creation.box(extents=extents).export(path)
    v = Vehicle.from_mesh(path, density=500.0)
    mp = v.mass_properties()
    assert v.name == "box"
    assert mp.mass == pytest.approx(500.0, rel=1e-9)
    assert_tensor_close(mp.inertia, box_inertia(extents, 500.0))
    assert len(set(v.facets.names)) == 6  # one name per flat face
    assert v.s_ref_m2 == pytest.approx(2.0) and v.b_ref_m == pytest.approx(1.0) and v.c_ref_m == pytest.approx(2.0)
    assert load_vehicle(path).mass_properties().mass == pytest.approx(2000.0, rel=1e-9)  # default density


def test_load_vehicle_by_name_and_unknown():
    assert load_vehicle("htv2_like").name == "htv2_like"
    assert load_vehicle(DEFAULT_TOML).name == "htv2_like"
    with pytest.raises(InputError, match="no vehicle 'nope'"):
        load_vehicle("nope")


# ------------------------------------------------------------------------------------------
# bad input: one clear error each
# ------------------------------------------------------------------------------------------


def _box_arrays():
    m = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    return np.array(m.vertices), np.array(m.faces)


def test_not_watertight():
    v, f = _box_arrays()
    with pytest.raises(InputError, match=r"not watertight: edge .* of facet \d+ is shared by 1 facet"):
        Vehicle("open", v, f[1:])


def test_inconsistent_winding():
    v, f = _box_arrays()
    f[3] = f[3][::-1]
    with pytest.raises(InputError, match=r"inconsistent winding: facets \d+ and \d+"):
        Vehicle("flipped", v, f)


def test_zero_area_facet():
    v, f = _box_arrays()
    f[2] = [f[2][0], f[2][0], f[2][1]]
    with pytest.raises(InputError, match="facet 2 has zero area"):
        Vehicle("flat", v, f)


def test_duplicate_facet():
    v, f = _box_arrays()
    f = np.vstack([f, f[5][[1, 2, 0]]])
    with pytest.raises(InputError, match="facets 5 and 12 are duplicates"):
        Vehicle("dup", v, f)


def test_inward_winding_is_non_positive_volume():
    v, f = _box_arrays()
    with pytest.raises(InputError, match="non-positive volume"):
        Vehicle("inside-out", v, f[:, ::-1])


@pytest.mark.parametrize("density", [0.0, -5.0, float("nan")])
def test_bad_density(density):
    with pytest.raises(InputError, match="density_kg_m3"):
        box_vehicle((1, 1, 1), density=density)


def test_inertia_checks():
    with pytest.raises(InputError, match="not positive definite"):
        check_inertia(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match="symmetric"):
        check_inertia([[2.0, 0, 0.1], [0, 2.0, 0], [-0.1, 0, 2.0]])
    with pytest.raises(InputError, match=r"triangle inequality.*Ix \+ Iz = 3.0000 < Iy = 5.0000"):
        check_inertia(np.diag([1.0, 5.0, 2.0]))
    with pytest.warns(UnphysicalInertiaWarning, match="triangle inequality"):
        check_inertia(np.diag([1.0, 5.0, 2.0]), allow_unphysical=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_inertia(np.diag([1.0, 1.5, 2.0]))  # a real body passes silently


def _edited_default(tmp_path, old, new):
    """The default vehicle file with the first match of regex ``old`` (outside comments) replaced."""
    text = DEFAULT_TOML.read_text()
    pattern = re.compile(r"^(?!#)(.*?)" + old, re.MULTILINE)
    assert pattern.search(text), old
    path = tmp_path / "v.toml"
    path.write_text(pattern.sub(lambda m: m.group(1) + new, text, count=1))
    return path


@pytest.mark.parametrize(
    "old, new, message",
    [
        (r"density_kg_m3 = [0-9.]+\n", "", "missing key 'density_kg_m3'"),
        (r"c_ref_m = [0-9.]+\n", "", "missing key 'reference.c_ref_m'"),
        (r"density_kg_m3 = ", "colour = 1\ndensity_kg_m3 = ", "unknown key 'colour'"),
        (r"s_ref_m2 = ", "x_ref_m = 1.0\ns_ref_m2 = ", "unknown key 'reference.x_ref_m'"),
        (r"density_kg_m3 = [0-9.]+", 'density_kg_m3 = "2000"', "'density_kg_m3' must be a number, got str"),
        (r"density_kg_m3 = [0-9.]+", "density_kg_m3 = -1.0", "'density_kg_m3' must be > 0"),
        (r"span_m = [0-9.]+", 'span_m = "long"', r"'control_surface\[0\].span_m' must be a number"),
        (r"shape = \"fin\"", 'shape = "wing"', r"control_surface\[0\].shape must be \"fin\" or \"polygon\""),
        (r"channels = \{ rudder", "channels = { flap", r"unknown channel 'control_surface\[0\].channels.flap'"),
        (r"roll_hold_enabled", "roll_hold_gain", "unknown key 'sas.roll_hold_gain'"),
        (r"ABD = \[\"A\", \"B\", \"D\"\]", 'ABD = ["A", "D", "B"]', "inconsistent winding"),
        (r"BCD = \[\"B\", \"C\", \"D\"\]", "", r"not watertight: edge \[\d, \d\] of facet \d is shared by 1"),
        (r"BCD = \[\"B\", \"C\", \"D\"\]", 'BCD = ["B", "C", "E"]', "names vertex 'E'"),
        (r"BCD = \[\"B\", \"C\", \"D\"\]", 'BCD = ["B", "C", "D"]\nBCD2 = ["B", "C", "D"]', "duplicates"),
        (r"s_ref_m2 = [0-9.]+", "s_ref_m2 = 0.0", "'reference.s_ref_m2' must be > 0"),
        (
            r"\[sas\]",
            "[mass_properties]\ninertia_kg_m2 = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]\n\n[sas]",
            "not positive definite",
        ),
        (r"\[sas\]", "[mass_properties]\ninertia_kg_m2 = [[1.0, 0.0], [0.0, 1.0]]\n\n[sas]", "3x3"),
        (r"\[sas\]", "[mass_properties]\nmass_kg = -3.0\n\n[sas]", "'mass_properties.mass_kg' must be > 0"),
    ],
)
def test_bad_toml(tmp_path, old, new, message):
    with pytest.raises(InputError, match=message):
        Vehicle.from_toml(_edited_default(tmp_path, old, new))


def test_bad_toml_files(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = [\n")
    with pytest.raises(InputError, match="not valid TOML"):
        Vehicle.from_toml(broken)
    loop = tmp_path / "loop.toml"
    loop.write_text('extends = "loop.toml"\n')
    with pytest.raises(InputError, match="cycle"):
        Vehicle.from_toml(loop)
    orphan = tmp_path / "orphan.toml"
    orphan.write_text('extends = "missing.toml"\n')
    with pytest.raises(InputError, match=r"'extends' names 'missing\.toml'"):
        Vehicle.from_toml(orphan)
    with pytest.raises(InputError, match="does not exist"):
        Vehicle.from_toml(tmp_path / "none.toml")


def test_all_inward_toml_is_non_positive_volume(tmp_path):
    text = DEFAULT_TOML.read_text()
    for a, b in (
        ('["A", "C", "B"]', '["A", "B", "C"]'),
        ('["A", "B", "D"]', '["A", "D", "B"]'),
        ('["A", "D", "C"]', '["A", "C", "D"]'),
        ('["B", "C", "D"]', '["B", "D", "C"]'),
    ):
        text = text.replace(a, b)
    path = tmp_path / "v.toml"
    path.write_text(text)
    with pytest.raises(InputError, match="non-positive volume"):
        Vehicle.from_toml(path)


# ------------------------------------------------------------------------------------------
# CLI
# ------------------------------------------------------------------------------------------


def test_cli_json_for_a_box_file(tmp_path, capsys):
    extents = (3.0, 1.0, 0.5)  # exact in the STL's float32
    path = tmp_path / "slab.stl"
    trimesh.creation.box(extents=extents).export(path)
    assert cli.main(["geometry", "--vehicle", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    mass = 2000.0 * np.prod(extents)
    assert out["mass_kg"] == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(out["cg_m"], 0.0, atol=1e-12)
    assert np.array(out["inertia_kg_m2"]).shape == (3, 3)
    assert_tensor_close(np.array(out["inertia_kg_m2"]), box_inertia(extents, mass))
    assert len(out["facets"]) == 12 and "principal_moments_kg_m2" in out


def test_cli_report_shows_paper_values(capsys):
    assert cli.main(["geometry"]) == 0
    out = capsys.readouterr().out
    for text in ("24.8675", "395.1200", "2.1002", "548.5759", "Ix + Iz = 420.0 < Iy = 548.6", "ABD", "ACD"):
        assert text in out


def test_cli_bad_input_one_line_exit_2(tmp_path, capsys):
    path = _edited_default(tmp_path, "density_kg_m3 = 2000.0\n", "")
    assert cli.main(["geometry", "--vehicle", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing key 'density_kg_m3'" in err
    assert cli.main(["geometry", "--vehicle", str(tmp_path / "absent.stl")]) == 2
    assert "absent.stl" in capsys.readouterr().err


@pytest.mark.slow
def test_console_script_end_to_end(tmp_path):
    """The installed ``hsv`` entry point: JSON on success; one stderr line, exit 2, on bad input."""
    ok = subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", "geometry", "--vehicle", str(DEFAULT_TOML), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    data = json.loads(ok.stdout)
    assert data["inertia_kg_m2"][0][0] == pytest.approx(PAPER_IX, rel=1e-3)
    v, f = _box_arrays()
    open_mesh = tmp_path / "open.stl"
    trimesh.Trimesh(v, f[1:], process=False).export(open_mesh)
    bad = subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", "geometry", "--vehicle", str(open_mesh)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "not watertight" in bad.stderr and "Traceback" not in bad.stderr
