"""Deprecated alias of the 0.1 module ``hsv_jsbsim.export``, now split in two (see CHANGELOG.md):
the format writers and readers in :mod:`hsv_jsbsim.io.export`, the vehicle-level export (grids,
:func:`export_vehicle`, DAVE-ML with facet-flow values) in :mod:`hsv_jsbsim.aero.export`."""

import warnings

from hsv_jsbsim._deprecated import REMOVED_IN
from hsv_jsbsim.aero.export import *  # noqa: F403  (vehicle-level names win: write_daveml, export)
from hsv_jsbsim.aero.export import __all__ as _aero_all
from hsv_jsbsim.io.daveml import (  # noqa: F401  (the 0.1 module re-exported these too)
    StaticShot,
    check_tables,
    daveml_document,
    squeeze_singletons,
    table_dims,
)
from hsv_jsbsim.io.export import *  # noqa: F403
from hsv_jsbsim.io.export import __all__ as _io_all
from hsv_jsbsim.names import BODY_COEFFICIENTS, CHANNELS, COEFFICIENTS  # noqa: F401
from hsv_jsbsim.names import DAMPING_NAMES as DAMPING  # noqa: F401

BASE_DIMS = ("mach", "alpha", "beta")

__all__ = sorted(set(_io_all) | set(_aero_all))  # noqa: PLE0605  (sorted() returns a list)

warnings.warn(
    f"hsv_jsbsim.export is deprecated and will be removed in hsv_jsbsim {REMOVED_IN}; import "
    "hsv_jsbsim.io.export (formats) or hsv_jsbsim.aero.export (vehicle export, grids) instead",
    DeprecationWarning,
    stacklevel=2,
)
