"""The export formats and shipped export grids by name: light constants for the CLI's help.

:mod:`hsv_jsbsim.io.export` (the writers) and :mod:`hsv_jsbsim.aero.export` (the vehicle-level
export) use these; ``hsv --help`` reads them without importing xarray or the aero database.
"""

__all__ = ["FORMATS", "DEFAULT_GRID_NAME", "SMALL_GRID_NAME"]

#: Export format -> file suffix.
FORMATS = {"csv": ".csv", "daveml": ".dml", "netcdf": ".nc", "mat": ".mat", "jsbsim": ".xml"}
#: The shipped export grids (``data/grids/<name>.toml``).
DEFAULT_GRID_NAME = "export_default"
SMALL_GRID_NAME = "export_small"
