"""Deprecated alias: this module moved to :mod:`hsv_jsbsim.prms.levels` (see CHANGELOG.md)."""

from hsv_jsbsim._deprecated import moved

moved(__name__)
