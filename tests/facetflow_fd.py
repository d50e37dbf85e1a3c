"""Central differences of the facet-flow coefficients in the body rates, shared by the tests of
the damping derivatives (tests/test_facetflow.py, tests/test_aerodb.py)."""

from hsv_jsbsim.aero import facetflow as ff


def rate_central_difference(vehicle, coefficient, rate_index, h, mach, alpha_rad, beta_rad):
    """d(coefficient)/d(rate) by a central difference of :func:`facetflow.evaluate` with
    ``rates``: step ``h`` in the non-dimensional rate number ``rate_index`` (0: p b/2V,
    1: q c/2V, 2: r b/2V), the other two rates zero."""
    plus = [0.0, 0.0, 0.0]
    minus = [0.0, 0.0, 0.0]
    plus[rate_index], minus[rate_index] = h, -h
    hi = getattr(ff.evaluate(vehicle, mach, alpha_rad, beta_rad, rates=tuple(plus)), coefficient)
    lo = getattr(ff.evaluate(vehicle, mach, alpha_rad, beta_rad, rates=tuple(minus)), coefficient)
    return (hi - lo) / (2 * h)
