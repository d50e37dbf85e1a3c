"""Deprecated alias: this module moved to :mod:`hsv_jsbsim.jsbsim.predictions` (see CHANGELOG.md)."""

from hsv_jsbsim._deprecated import moved

moved(__name__)
