"""``hsv geometry [--vehicle NAME_OR_PATH] [--json]``: mass properties and facets of a vehicle.

Prints mass, CG, inertia about the CG (standard tensor, body axes x fwd, y right, z down),
principal moments, the facet table and the control surfaces.  For the default vehicle (and the
paper-inertia preset) the numbers Wei & Huang print stand beside ours.  ``--json`` prints one
JSON object instead (keys ``mass_kg``, ``cg_m``, ``inertia_kg_m2`` (3x3), ...).

:func:`summary` and :func:`format_report` are the library side, for ``hsv reproduce``.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np

from hsv_jsbsim.commands._common import add_vehicle

#: Vehicles whose report shows the paper's numbers beside ours.
PAPER_VEHICLES = ("htv2_like", "htv2_paper_inertia")


def _shows_paper(vehicle) -> bool:
    return vehicle.name in PAPER_VEHICLES


def summary(vehicle) -> dict:
    """JSON-ready dict of a vehicle's mass properties, reference values, facets and surfaces."""
    mp = vehicle.mass_properties()
    out = {
        "name": vehicle.name,
        "source": vehicle.source,
        "density_kg_m3": vehicle.density_kg_m3,
        "mass_properties_source": mp.source,
        "mass_kg": mp.mass,
        "volume_m3": mp.volume_m3,
        "cg_m": mp.cg.tolist(),
        "inertia_kg_m2": mp.inertia.tolist(),
        "Ixz_product_kg_m2": mp.Ixz,
        "principal_moments_kg_m2": mp.principal_moments.tolist(),
        "principal_axes": mp.principal_axes.tolist(),
        "reference": {"s_ref_m2": vehicle.s_ref_m2, "b_ref_m": vehicle.b_ref_m, "c_ref_m": vehicle.c_ref_m},
        "facets": [
            {
                "index": i,
                "surface": str(vehicle.facets.names[i]),
                "area_m2": float(vehicle.facets.areas_m2[i]),
                "normal": vehicle.facets.normals[i].tolist(),
                "centroid_m": vehicle.facets.centroids_m[i].tolist(),
            }
            for i in range(len(vehicle.facets))
        ],
        "control_surfaces": [
            {
                "name": c.name,
                "area_m2": c.area_m2,
                "centroid_m": c.centroid_m.tolist(),
                "normal": c.normal.tolist(),
                "hinge_point_m": c.hinge_point_m.tolist(),
                "hinge_axis": c.hinge_axis.tolist(),
                "deflection_limits_deg": list(c.deflection_limits_deg),
                "channels": dict(c.channels),
            }
            for c in vehicle.control_surfaces
        ],
        "sas": dict(vehicle.sas),
    }
    if _shows_paper(vehicle):
        paper = _geometry().paper_mass_properties()
        out["paper"] = {
            "citation": paper["citation"],
            "Ix_kg_m2": paper["Ix_kg_m2"],
            "Iy_kg_m2": paper["Iy_kg_m2"],
            "Iz_kg_m2": paper["Iz_kg_m2"],
            "Ixz_abs_kg_m2": paper["Ixz_abs_kg_m2"],
            "inertia_as_printed_kg_m2": paper["inertia_as_printed_kg_m2"],
        }
    return out


def format_report(vehicle) -> str:
    """A readable mass-properties and facet report (with the paper's numbers where they apply)."""
    mp = vehicle.mass_properties()
    I = mp.inertia.copy()
    I[np.abs(I) < 1e-12 * np.abs(I).max()] = 0.0  # no "-0.0000" from round-off
    lines = [
        f"vehicle {vehicle.name}" + (f"  ({vehicle.source})" if vehicle.source else ""),
        f"  {vehicle.description}" if vehicle.description else None,
        "  body axes: x forward, y right, z down; metres, kilograms",
        f"  density {vehicle.density_kg_m3:g} kg/m^3, volume {mp.volume_m3:.5f} m^3, mass {mp.mass:.3f} kg"
        f"  (mass properties: {mp.source})",
        f"  CG [m]            {mp.cg[0]:+.5f} {mp.cg[1]:+.5f} {mp.cg[2]:+.5f}",
        "  inertia about CG [kg m^2] (standard tensor, off-diagonals = -product integrals):",
    ]
    lines += [f"    [{r[0]:11.4f} {r[1]:11.4f} {r[2]:11.4f} ]" for r in I]
    lines.append(f"  Ixz = +int x z dm = {mp.Ixz:+.4f} kg m^2")
    lines.append("  principal moments [kg m^2] " + "  ".join(f"{w:.4f}" for w in mp.principal_moments))
    lines.append(
        f"  reference: S_ref {vehicle.s_ref_m2:.4f} m^2, b_ref {vehicle.b_ref_m:.4f} m, c_ref {vehicle.c_ref_m:.4f} m"
    )
    if _shows_paper(vehicle):
        paper = _geometry().paper_mass_properties()
        lines.append("")
        lines.append("  against Wei & Huang (inertia about the CG, kg m^2):")
        lines.append(f"    {'':5s} {'ours':>10s} {'paper':>10s} {'diff':>9s}")
        rows = (
            ("Ix", mp.Ixx, paper["Ix_kg_m2"]),
            ("Iz", mp.Izz, paper["Iz_kg_m2"]),
            ("|Ixz|", abs(mp.Ixz), paper["Ixz_abs_kg_m2"]),
            ("Iy", mp.Iyy, paper["Iy_kg_m2"]),
        )
        for label, ours, theirs in rows:
            lines.append(f"    {label:5s} {ours:10.4f} {theirs:10.4f} {100 * (ours / theirs - 1):+8.3f}%")
        ix, iy, iz = paper["Ix_kg_m2"], paper["Iy_kg_m2"], paper["Iz_kg_m2"]
        printed = paper["inertia_as_printed_kg_m2"]
        lines.append(
            f"    The paper's Iy cannot belong to a rigid body: Ix + Iz = {ix + iz:.1f} < Iy = {iy:.1f}"
            " (every body has Ix + Iz - Iy = 2 int y^2 dm >= 0)."
        )
        lines.append(
            f"    The paper prints I_xz = {printed[0][2]:+.4f} and I_zx = {printed[2][0]:+.4f}; our body's"
            f" symmetric tensor has inertia[0][2] = inertia[2][0] = {I[0, 2]:+.4f}."
        )
    lines.append("")
    lines.append(f"  facets ({len(vehicle.facets)}):")
    lines.append(f"    {'#':>3s} {'surface':8s} {'area m^2':>9s}  {'normal':^26s}  {'centroid m':^28s}")
    f = vehicle.facets
    for i in range(len(f)):
        n, c = f.normals[i], f.centroids_m[i]
        lines.append(
            f"    {i:3d} {f.names[i]!s:8s} {f.areas_m2[i]:9.4f}  ({n[0]:+.4f} {n[1]:+.4f} {n[2]:+.4f})"
            f"  ({c[0]:+.4f} {c[1]:+.4f} {c[2]:+.4f})"
        )
    lines.append(f"    total wetted area {f.areas_m2.sum():.4f} m^2")
    if vehicle.control_surfaces:
        lines.append("")
        lines.append(f"  control surfaces ({len(vehicle.control_surfaces)}), thin massless plates:")
        for c in vehicle.control_surfaces:
            mix = ", ".join(f"{k} {g:+g}" for k, g in c.channels.items()) or "none"
            cc = c.centroid_m
            lines.append(
                f"    {c.name:20s} area {c.area_m2:.4f} m^2, centroid ({cc[0]:+.3f} {cc[1]:+.3f} {cc[2]:+.3f}) m,"
                f" limits {c.deflection_limits_deg[0]:+g}/{c.deflection_limits_deg[1]:+g} deg, channels: {mix}"
            )
    if vehicle.sas:
        lines.append("")
        lines.append("  SAS gains: " + ", ".join(f"{k} = {v:g}" for k, v in vehicle.sas.items()))
    return "\n".join(x for x in lines if x is not None)


def _geometry():
    from hsv_jsbsim.vehicle import geometry  # inside: see hsv_jsbsim.commands._common

    return geometry


def run(args) -> int:
    geometry = _geometry()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", geometry.UnphysicalInertiaWarning)
        vehicle = geometry.load_vehicle(args.vehicle)
    for w in caught:
        print(f"hsv: warning: {w.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary(vehicle), indent=2))
    else:
        print(format_report(vehicle))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "geometry",
        help="mass properties, facets and control surfaces of a vehicle",
        description="Mass, CG, inertia about the CG, principal moments, facets and control surfaces of a"
        " vehicle (body axes x forward, y right, z down; SI); for the default vehicle the paper's numbers"
        " side by side.",
    )
    add_vehicle(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    p.set_defaults(func=run)


__all__ = ["format_report", "register", "run", "summary"]
