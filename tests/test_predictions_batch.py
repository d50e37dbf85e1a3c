"""The reduced-model predictions of many runs at once (issue 17).

``predicted_growth_batch`` builds the Mathieu coefficients and the lateral models once over all
runs.  Two checks:

* against the per-run computation of 0.2 (``_predicted_growth_reference``: scalar calls of
  ``mathieu_coefficients`` and ``linear_model`` for one run, the slow path kept as the
  reference): every number within 1e-12 relative (growth rates within 1e-12 log10/s), every
  text equal.  Not bit for bit: numpy evaluates some scalar operations (``x ** y`` on numpy
  scalars, in the atmosphere) with the C library instead of its array loops, 1 ulp apart;
* against itself: a run's dict is the same, ``==`` on every value, whatever runs share its batch
  and in whatever order, and equal to ``predicted_growth`` (a batch of one).  A Monte Carlo row
  must not depend on which runs were predicted with it (``tests/test_determinism.py``).
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.jsbsim.predictions import _predicted_growth_reference, predicted_growth, predicted_growth_batch
from hsv_jsbsim.vehicle.geometry import load_vehicle

SINE = {"model": "sine", "freq_hz": 1.0, "scale": 1.0}

#: (altitude_m, mach, alpha_deg, fluctuation, assumptions, tau_s, alpha_trim_deg, elevator_trim_deg)
RUNS = [
    (20000.0, 10.0, 0.0, SINE, "paper", None, None, None),
    (25000.0, 7.3, 0.4, {"model": "sine", "freq_hz": 3.0, "scale": 10.0}, "paper", None, None, None),
    (31000.0, 6.2, -0.7, {"model": "sine", "freq_hz": 0.5, "scale": 300.0}, "paper", None, None, None),
    (22000.0, 9.1, 0.0, None, "paper", None, None, None),
    (27000.0, 8.0, 0.2, {"model": "sine-additive", "freq_hz": 2.0, "scale": 1.0}, "paper", None, None, None),
    (24000.0, 8.5, 0.0, {"model": "broadband", "scale": 1.0}, "paper", 0.0123, None, None),
    (24000.0, 8.5, 0.0, {"model": "broadband", "scale": 1.0}, "paper", None, None, None),
    (
        26000.0,
        7.0,
        0.0,
        {"model": "multi-sine", "freqs_hz": [1.0, 2.0], "amplitudes": [1.0, 0.5], "scale": 2.0},
        "paper",
        None,
        None,
        None,
    ),
    (20000.0, 10.0, 0.0, dict(SINE, amplitude="rms"), "paper", None, None, None),
    (20000.0, 10.0, 0.0, SINE, "full", None, 0.8123, -0.4567),
    (30000.0, 8.0, 0.0, {"model": "sine", "freq_hz": 2.0, "scale": 20.0}, "full", None, 1.9, -1.2),
    (35000.0, 6.0, 0.0, None, "full", None, 2.5, None),
    (25000.0, 9.0, 0.0, {"model": "broadband", "scale": 1.0}, "full", 0.01, 1.1, -0.3),
    (28000.0, 7.5, 0.0, SINE, "full", None, None, None),  # the tables' vertical trim
]


def _one(v, r, fn=predicted_growth) -> dict:
    alt, mach, alpha, fl, asm, tau, trim, elev = r
    return fn(
        v, alt, mach, alpha, fluctuation=fl, assumptions=asm, tau_s=tau, alpha_trim_deg=trim, elevator_trim_deg=elev
    )


#: growth rates compared in absolute terms [log10/s] (near 0 a relative tolerance means nothing)
K_KEYS = {"k_mathieu", "k_lateral", "k_lateral_unforced"}


def tolerance(key: str, want: dict) -> float:
    """1e-12: absolute for growth rates [log10/s]; for a and b relative to |a| + |b| (b is a
    central difference over +-0.1 deg of beta of moments the size of a's, so its last digits
    carry that cancellation: 2e-12 of b seen); relative for the rest."""
    if key in K_KEYS:
        return 1e-12
    if key in ("a_per_s2", "b_per_s2"):
        return 1e-12 * (abs(want["a_per_s2"]) + abs(want["b_per_s2"]))
    return 1e-12 * abs(want[key])


def assert_close(got: dict, want: dict, what) -> None:
    """Same keys in the same order, texts and None equal, numbers within :func:`tolerance`."""
    assert list(got) == list(want), what
    for k, w in want.items():
        g = got[k]
        if isinstance(w, float) and isinstance(g, float):
            assert abs(g - w) <= tolerance(k, want), (what, k, g, w)
        else:
            assert g == w, (what, k, g, w)


def _batch(v, runs) -> list[dict]:
    cols = list(zip(*runs, strict=True))
    return predicted_growth_batch(
        v, cols[0], cols[1], cols[2], list(cols[3]), list(cols[4]), list(cols[5]),
        alpha_trim_deg=list(cols[6]), elevator_trim_deg=list(cols[7]),
    )  # fmt: skip


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("htv2_like")


@pytest.fixture(scope="module")
def reference(vehicle):
    return [_one(vehicle, r) for r in RUNS]


@pytest.mark.slow
def test_the_batch_equals_the_per_run_computation_within_1e_12(vehicle, reference):
    got = _batch(vehicle, RUNS)
    assert len(got) == len(reference)
    for r, g, want in zip(RUNS, got, reference, strict=True):
        assert g == want, r  # predicted_growth is the batch of one, bit for bit
        assert_close(g, _one(vehicle, r, _predicted_growth_reference), r)
    # the cases the batch must cover are there: a lateral k and none, a mechanism of each kind
    assert any(w["k_lateral"] is None for w in reference) and any(w["k_lateral"] is not None for w in reference)
    assert any(w["k_mathieu"] is not None and w["k_mathieu"] > 0.1 for w in reference)  # a tongue
    assert any("vertical trim" in w["lateral_note"] for w in reference)


@pytest.mark.slow
def test_a_run_does_not_depend_on_the_runs_beside_it(vehicle, reference):
    """Shuffled sub-batches of every size: each run's dict is its own-run one."""
    rng = random.Random(17)
    for size in (1, 2, 5, len(RUNS)):
        order = list(range(len(RUNS)))
        rng.shuffle(order)
        for k in range(0, len(order), size):
            idx = order[k : k + size]
            for i, g in zip(idx, _batch(vehicle, [RUNS[i] for i in idx]), strict=True):
                assert g == reference[i], (size, RUNS[i])


@pytest.mark.slow
def test_many_paper_runs_equal_their_own_runs(vehicle):
    """40 random paper-assumption conditions (the Monte Carlo case): the batch == per run."""
    rng = np.random.default_rng(3)
    runs = [
        (
            float(rng.uniform(18e3, 35e3)),
            float(rng.uniform(6.0, 10.0)),
            float(rng.uniform(-1.5, 1.5)),
            {"model": "sine", "freq_hz": float(rng.uniform(0.5, 5.0)), "scale": float(rng.uniform(0.0, 20.0))},
            "paper",
            None,
            None,
            None,
        )
        for _ in range(40)
    ]
    got = _batch(vehicle, runs)
    for r, g in zip(runs, got, strict=True):
        assert g == _one(vehicle, r), r
        assert_close(g, _one(vehicle, r, _predicted_growth_reference), r)


def test_bad_input_is_one_clear_error(vehicle):
    with pytest.raises(InputError, match="one value per run"):
        predicted_growth_batch(vehicle, [20e3, 30e3], [8.0], [0.0, 0.0], [None, None], "paper")
    with pytest.raises(InputError, match="tau_s needs one value per run"):
        predicted_growth_batch(vehicle, [20e3], [8.0], [0.0], [None], "paper", tau_s=[0.1, 0.2])
    assert predicted_growth_batch(vehicle, [], [], [], [], "paper") == []
    with pytest.raises(InputError):  # a condition outside the envelope, as for one run
        predicted_growth_batch(vehicle, [20e3, 20e3], [8.0, 99.0], [0.0, 0.0], [None, None], "paper")
