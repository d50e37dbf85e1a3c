"""hsv_jsbsim: a hypersonic-vehicle extension of the JSBSim flight-dynamics engine.

The physics chain of Wei & Huang, "Lateral Stability Analysis of Hypersonic Vehicle under
Pressure Fluctuation by Solving Mathieu Differential Equation", one subpackage per discipline,
in the order the chain runs (``docs/architecture.md`` draws the layers):

======================  =====================================================================
``hsv_jsbsim.vehicle``  faceted geometry, control surfaces, mass properties
``hsv_jsbsim.aero``     atmosphere, gas dynamics, boundary layer, facet flow, aero database
``hsv_jsbsim.prms``     pressure-fluctuation levels per facet, Mathieu coefficients, signals
``hsv_jsbsim.stability``  Mathieu / Floquet analysis, the 4-state lateral model, trim and
                        SAS design on the tables, growth-rate estimation from histories
``hsv_jsbsim.jsbsim``   the JSBSim aircraft and scripts, runs with injected p_rms moments
``hsv_jsbsim.batch``    Monte Carlo studies over altitude and Mach (local or Dask)
``hsv_jsbsim.io``       files: atomic output, TOML, JSON, exports (CSV, NetCDF, MAT, DAVE-ML)
``hsv_jsbsim.plots``    figures (drawing only)
``hsv_jsbsim.report``   ``hsv reproduce``: the paper end to end
======================  =====================================================================

The names below are the public API.  They are imported lazily (PEP 562), so ``import
hsv_jsbsim`` and ``hsv --help`` stay fast; each is documented where it is defined.

Units are SI inside the package; degrees appear only in names ending in ``_deg``.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"

#: Public name -> (module, attribute).
_API = {
    "InputError": ("hsv_jsbsim.errors", "InputError"),
    "Vehicle": ("hsv_jsbsim.vehicle.geometry", "Vehicle"),
    "MassProperties": ("hsv_jsbsim.vehicle.geometry", "MassProperties"),
    "load_vehicle": ("hsv_jsbsim.vehicle.geometry", "load_vehicle"),
    "default_vehicle": ("hsv_jsbsim.vehicle.geometry", "default_vehicle"),
    "atmosphere": ("hsv_jsbsim.aero.atmosphere", "atmosphere"),
    "build_database": ("hsv_jsbsim.aero.database", "build"),
    "mathieu_coefficients": ("hsv_jsbsim.prms.levels", "mathieu_coefficients"),
    "mathieu_growth_rate": ("hsv_jsbsim.stability.mathieu", "growth_rate"),
    "stability_chart": ("hsv_jsbsim.stability.mathieu", "stability_chart"),
    "transition_curves": ("hsv_jsbsim.stability.mathieu", "transition_curves"),
    "linear_model": ("hsv_jsbsim.stability.lateral", "linear_model"),
    "estimate_growth": ("hsv_jsbsim.stability.growth", "estimate_growth"),
    "simulate": ("hsv_jsbsim.jsbsim.simulation", "simulate"),
    "run_script": ("hsv_jsbsim.jsbsim.simulation", "run_script"),
    "stability_along": ("hsv_jsbsim.stability.trajectory", "stability_along"),
    "run_trajectory": ("hsv_jsbsim.jsbsim.trajectory", "run_trajectory"),
    "write_aircraft": ("hsv_jsbsim.jsbsim.aircraft", "write_aircraft"),
    "load_study": ("hsv_jsbsim.batch.study", "load_study"),
    "run_study": ("hsv_jsbsim.batch.runner", "run_study"),
    "load_results": ("hsv_jsbsim.batch.runner", "load_results"),
    "read_daveml": ("hsv_jsbsim.io.daveml", "read_daveml"),
    "reproduce": ("hsv_jsbsim.report.reproduce", "reproduce"),
    "fit_fins": ("hsv_jsbsim.stability.fins", "fit_fins"),
}

__all__ = ["__version__", *_API]  # noqa: PLE0604  (_API is a dict of names: its keys are strings)


def __getattr__(name: str):
    try:
        module, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'hsv_jsbsim' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(_API))
