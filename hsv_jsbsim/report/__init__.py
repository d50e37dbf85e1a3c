"""The ``hsv reproduce`` report: the document model and renderer (:mod:`.document`), one
module per stage of Wei & Huang's chain (:mod:`.stages`), run in order by :mod:`~hsv_jsbsim.report.reproduce`;
the numbers the stages compute beyond a single library call (:mod:`.analyses`) and the paper's
published numbers (:mod:`.paper`, from ``data/reference/paper_numbers.toml``).

``hsv_jsbsim.report`` was a module in 0.1; its names (``Context``, ``Section``,
``markdown_table``, ``run_stages``, ``write_report``) still resolve here, with a
DeprecationWarning, until 0.3 (CHANGELOG.md).
"""

import importlib
import warnings

_OLD_NAMES = ("Context", "Section", "markdown_table", "run_stages", "write_report")


def __getattr__(name):
    if name in _OLD_NAMES:
        warnings.warn(
            f"hsv_jsbsim.report.{name} is deprecated; import it from hsv_jsbsim.report.document",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module("hsv_jsbsim.report.document"), name)
    raise AttributeError(f"module 'hsv_jsbsim.report' has no attribute {name!r}")
