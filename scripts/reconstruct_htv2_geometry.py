"""Reconstruct Wei & Huang's four-facet HTV-2-like body from its published inertia.

The paper (Wei & Huang, "Lateral Stability Analysis of Hypersonic Vehicle under Pressure
Fluctuation by Solving Mathieu Differential Equation") gives a uniform tetrahedron (density
2000 kg/m^3) with Ix = 24.8675, Iz = 395.1200 and |Ixz| = 2.1002 kg m^2, but not its geometry.
We take the symmetric tetrahedron

    A = (0, 0, 0), B = (-L, -s, zB), C = (-L, s, zB), D = (-L, 0, zB - h)   [m, body axes]

(A the nose, ABC the lower surface, D the top of the base) and pick, of the one-parameter
family that matches the three numbers, the shortest body: minimise L subject to the three
equalities (SLSQP).  The inertia of a tetrahedron comes from the exact closed form
int r r^T dV = V/20 (sum_i v_i v_i^T + S S^T), S = sum_i v_i (Tonon 2004).

Run:  python scripts/reconstruct_htv2_geometry.py   (prints the vertices for the TOML and the
inertia trimesh computes from the rounded vertices).
"""

import numpy as np
import trimesh
from scipy.optimize import minimize

PAPER = np.array([24.8675, 395.1200, 2.1002])  # Ix, Iz, |Ixz| [kg m^2]
DENSITY = 2000.0  # kg/m^3


def vertices(params):
    L, s, h, zb = params
    return np.array([[0.0, 0.0, 0.0], [-L, -s, zb], [-L, s, zb], [-L, 0.0, zb - h]])


def tetra_inertia(v, density=DENSITY):
    """Mass [kg] and standard inertia tensor about the centroid [kg m^2] of a tetrahedron."""
    vol = abs(np.linalg.det(v[1:] - v[0])) / 6.0
    S = v.sum(axis=0)
    second = vol / 20.0 * (v.T @ v + np.outer(S, S)) - vol * np.outer(S / 4, S / 4)
    second *= density
    return density * vol, np.trace(second) * np.eye(3) - second


def residual(params):
    _, inertia = tetra_inertia(vertices(params))
    return (np.array([inertia[0, 0], inertia[2, 2], -inertia[0, 2]]) - PAPER) / PAPER


def main():
    res = minimize(
        lambda p: p[0],
        x0=[3.8, 0.51, 0.54, 0.16],
        method="SLSQP",
        constraints=[{"type": "eq", "fun": residual}],
        options={"ftol": 1e-15, "maxiter": 1000},
    )
    L, s, h, zb = res.x
    mass, _ = tetra_inertia(vertices(res.x))
    print(
        f"solution: L = {L:.6f} m, s = {s:.6f} m, h = {h:.6f} m, zB = {zb:.6f} m, "
        f"mass = {mass:.3f} kg, max |residual| = {np.abs(residual(res.x)).max():.1e}"
    )
    rounded = np.round(vertices(res.x), 5)
    for name, p in zip("ABCD", rounded, strict=True):
        print(f"  {name} = [{p[0]:.5f}, {p[1]:.5f}, {p[2]:.5f}]")
    mesh = trimesh.Trimesh(rounded, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], process=False)
    mesh.density = DENSITY
    I = mesh.moment_inertia
    print(f"rounded vertices, trimesh: mass {mesh.mass:.3f} kg, CG {np.round(mesh.center_mass, 5).tolist()} m")
    for label, ours, paper in (("Ix", I[0, 0], PAPER[0]), ("Iz", I[2, 2], PAPER[1]), ("Ixz", -I[0, 2], PAPER[2])):
        print(f"  {label:3s} = {ours:10.4f} kg m^2  paper {paper:9.4f}  ({100 * (ours / paper - 1):+.4f} %)")
    print(f"  Iy  = {I[1, 1]:10.4f} kg m^2  (paper 548.5759, impossible: Ix + Iz = {PAPER[0] + PAPER[1]:.1f})")


if __name__ == "__main__":
    main()
