"""The stages of ``hsv reproduce``, one module per claim or figure of Wei & Huang's note.

Each module defines one ``stage_*(ctx) -> Section`` (see :mod:`hsv_jsbsim.report.document`):
it calls the library and :mod:`hsv_jsbsim.report.analyses`, writes its CSVs and PNGs, and
formats the numbers beside the paper's (:func:`hsv_jsbsim.report.paper.paper_numbers`).
"""
