"""Hatchling build hook: ship the repository's data, aircraft and scripts inside the wheel.

``data/``, ``aircraft/`` and ``scripts/`` stay at the top of the repository (an editable install
reads them there, see :mod:`hsv_jsbsim.io.files`).  A regular wheel copies them into the
package, as ``hsv_jsbsim/_data`` (the ``data/`` contents), ``hsv_jsbsim/_data/aircraft`` and
``hsv_jsbsim/_data/scripts``, where :mod:`hsv_jsbsim.io.files` finds them with
:mod:`importlib.resources`.  An editable wheel gets no copy (a ``force-include`` table in
``pyproject.toml`` would put a stale 15 MB copy into ``site-packages`` at every ``pip install -e``).
"""

from __future__ import annotations

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

#: repository folder -> its place in the wheel
SHIPPED = {
    "data": "hsv_jsbsim/_data",
    "aircraft": "hsv_jsbsim/_data/aircraft",
    "scripts": "hsv_jsbsim/_data/scripts",
}


class ShippedDataHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name == "wheel" and version == "standard":
            build_data["force_include"].update(SHIPPED)
