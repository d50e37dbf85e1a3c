"""The report's verdicts: every threshold has a reason, the verdict words come from one function,
each verdict follows from computed numbers, and no report module writes a fixed verdict."""

import ast
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hsv_jsbsim.report as report_pkg
from hsv_jsbsim.io.files import data_path
from hsv_jsbsim.report.analyses import ConclusionNumbers
from hsv_jsbsim.report.stages.conclusions import conclusion_verdicts, conclusions_text
from hsv_jsbsim.report.verdicts import threshold, thresholds, verdict
from hsv_jsbsim.stability import mathieu
from hsv_jsbsim.stability.mechanism import K_NEUTRAL_LOG10_PER_S

#: Verdict phrases that only hsv_jsbsim.report.verdicts.verdict may write.
VERDICT_PHRASES = re.compile(r"\b(holds|does not hold|not hold|not checked|undetermined)\b", re.I)


def test_every_threshold_has_a_value_and_a_reason():
    raw = tomllib.loads(Path(data_path("reference", "verdict_thresholds.toml")).read_text())
    assert raw, "no thresholds"
    for name, entry in raw.items():
        assert math.isfinite(float(entry["value"])), name
        assert len(entry.get("reason", "").split()) >= 8, f"threshold {name!r} needs a reason"
        assert entry.get("unit"), f"threshold {name!r} needs a unit"
    assert set(thresholds()) == set(raw)
    assert all(t.value == float(raw[n]["value"]) for n, t in thresholds().items())


def test_neutral_band_is_the_mechanism_modules():
    # the report's neutral band and stability.mechanism's must be the same number
    assert threshold("k_neutral") == K_NEUTRAL_LOG10_PER_S


def test_verdict_words():
    assert verdict(True) == "holds"
    assert verdict(False) == "does not hold"
    assert verdict(None) == "undetermined"


def _numbers(a, b, k_neg_a):
    """ConclusionNumbers from computed 1-DOF numbers at (a, b), the rest neutral."""
    ks = [float(mathieu.growth_rate(a, b, f)) for f in (1.0, 10.0, 100.0)]
    aa, bb = np.meshgrid(np.linspace(0.5, 120, 60), np.linspace(0.5, 120, 60))
    frac = {f: float(np.mean(mathieu.growth_rate(aa, bb, f) > 1e-6)) for f in (1.0, 10.0, 100.0)}
    yd = pd.DataFrame(
        {
            "freq_hz": [1.0],
            "mach": [10.0],
            "altitude_m": [20e3],
            "scale": [1.0],
            "k_without": [-1.0],
            "gain_deg_per_deg_s": [0.0],
            "k_with": [-1.0],
            "k_map_max_with_gain": [-1.0],
        }
    )
    return ConclusionNumbers(
        a20=a,
        b20=b,
        k_nominal_max=max(ks),
        onset={f: mathieu.onset_scale(a, b, f) for f in (1.0, 10.0, 100.0)},
        tongue_scales={1.0: None, 10.0: None, 100.0: None},
        k_negative_a=k_neg_a,
        unstable_fraction=frac,
        first_tongue_a={f: (np.pi * f) ** 2 for f in (1.0, 10.0, 100.0)},
        a_over_b=a / b,
        a_over_b_by_altitude={20e3: a / b},
        jsbsim=None,
        yaw_damper=yd,
        worst_design_k=-1.0,
        yaw_damper_holds=True,
        worst_mechanism="stable",
    )


def test_conclusion_1_holds_inside_a_tongue_and_not_between():
    # (a, b) = (66.24, 152.5) lies inside the 1 Hz tongue (k ~ 1.196 log10/s); b = 2.226 between tongues
    inside = _numbers(66.24, 2.226 * 68.5, float(mathieu.growth_rate(-10.0, 0.0, 1.0)))
    between = _numbers(66.24, 2.226, float(mathieu.growth_rate(10.0, 0.0, 1.0)))
    assert inside.k_nominal_max == pytest.approx(1.196, abs=0.01)
    v_in = conclusion_verdicts(inside, {}, {}, 140.0)
    v_out = conclusion_verdicts(between, {}, {}, 140.0)
    assert v_in["1_paper_level"] is True and v_out["1_paper_level"] is False
    # conclusion 2 from the closed form k = sqrt(-a)/ln 10 of a < 0 and from a > 0, b = 0 (neutral)
    assert inside.k_negative_a == pytest.approx(math.sqrt(10.0) / math.log(10.0), rel=1e-9)
    assert v_in["2"] is True and v_out["2"] is False
    assert v_in["3"] is True  # 1 Hz has tongues in the window, 10 and 100 Hz none
    text_in = conclusions_text(inside, {}, {}, 140.0)
    text_out = conclusions_text(between, {}, {}, 140.0)
    assert "1. *" in text_in and f"**{verdict(True)}** at that level" in text_in
    assert f"**{verdict(False)}** at that level" in text_out
    assert "onset" in text_out and "34.0" in text_out  # the onset scale at 1 Hz is quoted


def test_conclusions_5_6_from_the_numbers():
    c = _numbers(66.24, 2.226, 0.0)
    good = conclusion_verdicts(
        c, {"at_paper_db": 141.0, "altitude_spread": 1e-12}, {"false_unstable_fraction": 0.001}, 140.0
    )
    bad = conclusion_verdicts(
        c, {"at_paper_db": 154.0, "altitude_spread": 0.2}, {"false_unstable_fraction": 0.227}, 140.0
    )
    assert (good["5a"], good["5b"], good["6"]) == (True, True, True)
    assert (bad["5a"], bad["5b"], bad["6"]) == (False, False, False)
    missing = conclusion_verdicts(c, {}, {}, 140.0)
    assert missing["5a"] is None and missing["6"] is None and missing["7"] is None


def test_conclusion_7_from_jsbsim_errors():
    c = _numbers(66.24, 2.226, 0.0)
    c.jsbsim = dict(err_paper=0.004, err_full=0.02, err_1dof=2.6, dk_max=2.6)
    assert conclusion_verdicts(c, {}, {}, 140.0)["7"] is False
    c.jsbsim = dict(err_paper=0.004, err_full=0.02, err_1dof=0.01, dk_max=0.01)
    assert conclusion_verdicts(c, {}, {}, 140.0)["7"] is True


def _string_constants(tree, skip_function):
    """Every string constant of a module that is not a docstring and not in ``skip_function``."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            body = getattr(node, "body", [])
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
                docstrings.add(id(body[0].value))
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name == skip_function:
            skipped |= {id(n) for n in ast.walk(node)}
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docstrings
            and id(node) not in skipped
        ):
            yield node.lineno, node.value


def test_no_fixed_verdict_in_the_report_code():
    root = Path(report_pkg.__file__).parent
    offenders = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        skip = "verdict" if path.name == "verdicts.py" else None
        for lineno, value in _string_constants(tree, skip):
            if VERDICT_PHRASES.search(value):
                offenders.append(f"{path.relative_to(root)}:{lineno}: {value!r}")
    assert not offenders, "fixed verdict phrases outside verdicts.verdict:\n" + "\n".join(offenders)


def test_the_grep_finds_a_planted_verdict():
    tree = ast.parse('def f():\n    """Docstring holds."""\n    return "the claim holds"\n')
    found = [v for _, v in _string_constants(tree, None) if VERDICT_PHRASES.search(v)]
    assert found == ["the claim holds"]
