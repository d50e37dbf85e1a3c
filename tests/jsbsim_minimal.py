"""A minimal JSBSim aircraft written into a temporary folder, for tests that need a loaded FDM
(the atmosphere test, the simulation's refusal of a foreign aircraft, the exported
<aerodynamics> section flown in JSBSim)."""

from pathlib import Path

MINIMAL_AIRCRAFT = """<?xml version="1.0"?>
<fdm_config name="{name}" version="2.0" release="ALPHA">
  <fileheader><author>hsv_jsbsim tests</author><description>{description}</description></fileheader>
  <metrics>
    <wingarea unit="M2"> {s_ref_m2!r} </wingarea>
    <wingspan unit="M"> {b_ref_m!r} </wingspan>
    <chord unit="M"> {c_ref_m!r} </chord>
    <location name="AERORP" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </metrics>
  <mass_balance>
    <ixx unit="KG*M2"> {ixx!r} </ixx><iyy unit="KG*M2"> {iyy!r} </iyy><izz unit="KG*M2"> {izz!r} </izz>
    <emptywt unit="KG"> {mass_kg!r} </emptywt>
    <location name="CG" unit="M"><x>0</x><y>0</y><z>0</z></location>
  </mass_balance>
  <ground_reactions>
    <contact type="STRUCTURE" name="NOSE">
      <location unit="M"><x>-1</x><y>0</y><z>-0.1</z></location>
      <static_friction>0.5</static_friction><dynamic_friction>0.5</dynamic_friction>
      <spring_coeff unit="N/M">100000</spring_coeff><damping_coeff unit="N/M/SEC">1000</damping_coeff>
    </contact>
  </ground_reactions>
  <propulsion/>
  <flight_control name="none"/>
{aerodynamics_section}
</fdm_config>
"""


def write_minimal_aircraft(
    root: Path,
    name: str = "testbody",
    aerodynamics: str = "",
    *,
    aerodynamics_section: str | None = None,
    s_ref_m2: float = 1.0,
    b_ref_m: float = 1.0,
    c_ref_m: float = 1.0,
    inertia_kg_m2: tuple = (10.0, 10.0, 10.0),
    mass_kg: float = 100.0,
    description: str = "minimal test body",
) -> Path:
    """Write ``root/aircraft/<name>/<name>.xml`` and return ``root``.

    ``aerodynamics`` is the inside of the ``<aerodynamics>`` element; ``aerodynamics_section``
    (instead) a whole ``<aerodynamics>`` element, such as :func:`hsv_jsbsim.io.export.write_jsbsim`
    writes.  Reference values in m^2 and m, diagonal inertia (Ixx, Iyy, Izz) in kg m^2.
    """
    if aerodynamics_section is None:
        aerodynamics_section = f"  <aerodynamics>\n{aerodynamics}\n  </aerodynamics>"
    ixx, iyy, izz = (float(x) for x in inertia_kg_m2)
    folder = Path(root) / "aircraft" / name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.xml").write_text(
        MINIMAL_AIRCRAFT.format(
            name=name,
            description=description,
            s_ref_m2=float(s_ref_m2),
            b_ref_m=float(b_ref_m),
            c_ref_m=float(c_ref_m),
            ixx=ixx,
            iyy=iyy,
            izz=izz,
            mass_kg=float(mass_kg),
            aerodynamics_section=aerodynamics_section,
        )
    )
    return Path(root)
