"""Stage 1: the vehicle and its mass properties against the paper's."""

from __future__ import annotations

import pandas as pd

from hsv_jsbsim.io.markdown import markdown_table
from hsv_jsbsim.report.document import Context, Section
from hsv_jsbsim.vehicle.geometry import paper_mass_properties

TITLE = "1. Vehicle and mass properties"


def stage_geometry(ctx: Context) -> Section:
    """Stage 1: the vehicle and its mass properties against the paper's."""
    mp = ctx.vehicle.mass_properties()
    paper = paper_mass_properties()
    rows = [
        ("Ix", mp.Ixx, paper["Ix_kg_m2"]),
        ("Iy", mp.Iyy, paper["Iy_kg_m2"]),
        ("Iz", mp.Izz, paper["Iz_kg_m2"]),
        ("Ixz magnitude", abs(mp.Ixz), paper["Ixz_abs_kg_m2"]),
    ]
    frame = pd.DataFrame(
        [(n, ours, theirs, 100.0 * (ours / theirs - 1.0)) for n, ours, theirs in rows],
        columns=["quantity", "ours_kg_m2", "paper_kg_m2", "difference_percent"],
    )
    path = ctx.table("mass_properties", frame)
    ix, iy, iz = paper["Ix_kg_m2"], paper["Iy_kg_m2"], paper["Iz_kg_m2"]
    text = f"""
Mass {mp.mass:.2f} kg at {ctx.vehicle.density_kg_m3:g} kg/m^3, volume {mp.volume_m3:.4f} m^3,
CG ({mp.cg[0]:.4f}, {mp.cg[1]:.4f}, {mp.cg[2]:.4f}) m in body axes from the nose.
The product of inertia Ixz = +integral(x z dm) = {mp.Ixz:+.4f} kg m^2.

{markdown_table(frame)}

The body was reconstructed (the paper's geometry figure is not in its text) so that Ix, Iz and the
magnitude of Ixz match the paper's; `data/vehicles/{ctx.vehicle.name}.toml` says how. Iy cannot match:
for any rigid body Ix + Iz - Iy = 2 integral(y^2 dm) >= 0, but the paper's
Ix + Iz = {ix + iz:.1f} < Iy = {iy:.1f} kg m^2, so no mass distribution has the printed tensor
(its printed Ixz and Izx also differ in sign). Our Iy = {mp.Iyy:.1f} kg m^2 is what the body gives.
"""
    numbers = {f"{n}_ours": float(o) for n, o, _ in rows}
    return Section(TITLE, text, tables={"mass_properties": path}, numbers=numbers)
