"""The paper's published numbers that the report sets beside ours, read from one data file.

:func:`paper_numbers` reads ``data/reference/paper_numbers.toml`` (the conditions of Tables 1-2,
the text's L_beta and N_beta, the 140 dB peak of Figure 3 and where it lies, the frequencies of
Figure 4); each value there cites the table, figure or sentence of Wei & Huang it comes from.
Tables 1-2 themselves and the inertia matrix are ``paper_tables.csv`` and
``paper_mass_properties.toml`` in the same folder, read by
:func:`hsv_jsbsim.aero.database.paper_rows`, :func:`hsv_jsbsim.prms.levels.paper_mathieu_reference`
and :func:`hsv_jsbsim.vehicle.geometry.paper_mass_properties`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from hsv_jsbsim.io.files import data_path, read_toml

__all__ = ["PaperNumbers", "paper_numbers"]


@dataclass(frozen=True)
class PaperNumbers:
    """Wei & Huang's numbers (SI units; see the data file for the citation of each)."""

    mach: float  #: Tables 1-2: freestream Mach number
    alpha_deg: float  #: Tables 1-2: angle of attack [deg]
    altitudes_m: tuple[float, ...]  #: Tables 1-2: altitudes [m] (Table 1, Table 2)
    N_beta_Nm_per_deg: tuple[float, ...]  #: text after Table 2, per table
    L_beta_Nm_per_deg: tuple[float, ...]  #: text after Table 2, per table
    peak_spl_db: float  #: text after Figure 3: peak p_rms [dB re 20 uPa]
    peak_mach: float  #: ... achieved at this Mach number
    peak_altitude_m: float  #: ... and this altitude [m]
    figure3_surfaces: tuple[str, ...]  #: Figure 3: the lateral planes shown
    figure4_freqs_hz: tuple[float, ...]  #: Figure 4: forcing frequencies [Hz]
    citation: str


@lru_cache(maxsize=1)
def paper_numbers() -> PaperNumbers:
    """The numbers of ``data/reference/paper_numbers.toml`` (read once)."""
    d = read_toml(data_path("reference", "paper_numbers.toml"))
    t, f3, f4 = d["tables"], d["figure3"], d["figure4"]
    return PaperNumbers(
        mach=float(t["mach"]),
        alpha_deg=float(t["alpha_deg"]),
        altitudes_m=tuple(float(h) for h in t["altitudes_m"]),
        N_beta_Nm_per_deg=(float(t["table1_N_beta_Nm_per_deg"]), float(t["table2_N_beta_Nm_per_deg"])),
        L_beta_Nm_per_deg=(float(t["table1_L_beta_Nm_per_deg"]), float(t["table2_L_beta_Nm_per_deg"])),
        peak_spl_db=float(f3["peak_spl_db"]),
        peak_mach=float(f3["peak_mach"]),
        peak_altitude_m=float(f3["peak_altitude_m"]),
        figure3_surfaces=tuple(str(s) for s in f3["surfaces"]),
        figure4_freqs_hz=tuple(float(x) for x in f4["freqs_hz"]),
        citation=str(d["citation"]),
    )
