"""Deprecation aliases for the module paths of hsv_jsbsim 0.1 (the flat layout).

In 0.2 the package was reorganised by discipline (``vehicle/``, ``aero/``, ``prms/``,
``stability/``, ``jsbsim/``, ``batch/``, ``io/``, ``plots/``, ``report/``).  Each old module
file, for example ``hsv_jsbsim/facetflow.py``, is now a two-line alias that calls
:func:`moved`: importing it emits one :class:`DeprecationWarning` naming the new home and then
*is* the new module (``sys.modules`` holds the new module under the old name too), so
attributes, private helpers and ``monkeypatch.setattr`` act on the one real module.  The table
of old paths and their new homes, and the release in which the aliases go, are in
``CHANGELOG.md``.

``hsv_jsbsim.export`` is not in :data:`MOVED`: it was split into :mod:`hsv_jsbsim.io.export`
(formats) and :mod:`hsv_jsbsim.aero.export` (vehicle export), and ``hsv_jsbsim/export.py`` is a
small alias module re-exporting both with the DeprecationWarning.

Two old paths have no alias: ``hsv_jsbsim.atmosphere`` and ``hsv_jsbsim.reproduce`` are now the
public *functions* :func:`hsv_jsbsim.atmosphere` and :func:`hsv_jsbsim.reproduce`, and a module
of the same name would shadow them once imported.
"""

from __future__ import annotations

import importlib
import sys
import warnings

#: Old module path -> new module path.  ``CHANGELOG.md`` lists the same table.
MOVED = {
    "hsv_jsbsim.gasdynamics": "hsv_jsbsim.aero.gasdynamics",
    "hsv_jsbsim.boundary_layer": "hsv_jsbsim.aero.boundary_layer",
    "hsv_jsbsim.facetflow": "hsv_jsbsim.aero.facetflow",
    "hsv_jsbsim.aerodb": "hsv_jsbsim.aero.database",
    "hsv_jsbsim.fluctuation": "hsv_jsbsim.prms.levels",
    "hsv_jsbsim.signals": "hsv_jsbsim.prms.signals",
    "hsv_jsbsim.geometry": "hsv_jsbsim.vehicle.geometry",
    "hsv_jsbsim.hill": "hsv_jsbsim.stability._core.hill",
    "hsv_jsbsim.floquet": "hsv_jsbsim.stability._core.floquet",
    "hsv_jsbsim.broadband": "hsv_jsbsim.stability._core.broadband",
    "hsv_jsbsim.mathieu": "hsv_jsbsim.stability.mathieu",
    "hsv_jsbsim.growth": "hsv_jsbsim.stability.growth",
    "hsv_jsbsim.lateral": "hsv_jsbsim.stability.lateral",
    "hsv_jsbsim.predictions": "hsv_jsbsim.jsbsim.predictions",
    "hsv_jsbsim.jsbsim_xml": "hsv_jsbsim.io.jsbsim_xml",
    "hsv_jsbsim.jsbsim_model": "hsv_jsbsim.jsbsim.aircraft",
    "hsv_jsbsim.simulation": "hsv_jsbsim.jsbsim.simulation",
    "hsv_jsbsim.study": "hsv_jsbsim.batch.study",
    "hsv_jsbsim.montecarlo": "hsv_jsbsim.batch.runner",
    "hsv_jsbsim.mcrun": "hsv_jsbsim.batch.worker",
    "hsv_jsbsim.mcstore": "hsv_jsbsim.batch.store",
    "hsv_jsbsim.daveml": "hsv_jsbsim.io.daveml",
    "hsv_jsbsim.datafiles": "hsv_jsbsim.io.files",
    "hsv_jsbsim.plots_aero": "hsv_jsbsim.plots.aero",
    "hsv_jsbsim.plots_lateral": "hsv_jsbsim.plots.lateral",
    "hsv_jsbsim.plots_mathieu": "hsv_jsbsim.plots.mathieu",
    "hsv_jsbsim.plots_sim": "hsv_jsbsim.plots.simulation",
    "hsv_jsbsim.plots_mc": "hsv_jsbsim.plots.montecarlo",
}

#: The release that removes the aliases.
REMOVED_IN = "0.3"


def moved(old: str) -> None:
    """Make the module ``old`` an alias of its new home (:data:`MOVED`), with a DeprecationWarning."""
    new = MOVED[old]
    warnings.warn(
        f"{old} is deprecated and will be removed in hsv_jsbsim {REMOVED_IN}; import {new} instead",
        DeprecationWarning,
        stacklevel=3,
    )
    sys.modules[old] = importlib.import_module(new)
