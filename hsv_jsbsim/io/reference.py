"""The paper's published numbers (``data/reference``): Wei & Huang's Tables 1-2 and mass properties.

One module reads them, for whoever sets our results beside the paper's: the aero database
(:func:`hsv_jsbsim.aero.database.paper_rows`), the Mathieu reference of
:mod:`hsv_jsbsim.prms.levels`, the geometry report and the reproduction report.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from hsv_jsbsim.io.files import DATA_DIR, data_path, read_toml

__all__ = ["PAPER_TABLES_PATH", "PAPER_REFERENCE_PATH", "paper_tables", "paper_mass_properties"]

#: Wei & Huang's Tables 1 and 2, transcribed.
PAPER_TABLES_PATH = DATA_DIR / "reference" / "paper_tables.csv"
#: The paper's published mass properties, for side-by-side reports.
PAPER_REFERENCE_PATH = DATA_DIR / "reference" / "paper_mass_properties.toml"


def paper_tables() -> pd.DataFrame:
    """Wei & Huang's Tables 1 and 2 (``data/reference/paper_tables.csv``) as a DataFrame with
    columns ``table, altitude_m, mach, alpha_deg, beta_deg, Cx, Cy, Cz, Cl, Cm, Cn, L_Nm, N_Nm``,
    in the paper's own signs (see :mod:`hsv_jsbsim.prms.levels` for how they relate to ours)."""
    return pd.read_csv(data_path("reference", PAPER_TABLES_PATH.name), comment="#")


def paper_mass_properties() -> dict[str, Any]:
    """The mass properties printed in Wei & Huang's note (``data/reference/paper_mass_properties.toml``).

    Returns the parsed table: ``inertia_as_printed_kg_m2`` (3x3, as printed, not symmetric),
    ``Ix_kg_m2``, ``Iy_kg_m2``, ``Iz_kg_m2``, ``Ixz_abs_kg_m2``, ``density_kg_m3`` and the
    citation.
    """
    return read_toml(data_path("reference", PAPER_REFERENCE_PATH.name))
