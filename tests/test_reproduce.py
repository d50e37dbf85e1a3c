"""`hsv reproduce --quick` end to end: every stage runs, every table and figure is written, and
every number in the report is finite."""

import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.verdicts import threshold, verdict
from hsv_jsbsim.stability.mechanism import MECHANISMS

sys.path.insert(0, str(Path(__file__).parent))
from test_report_html import check_page

EXPECTED_TABLES = [
    "mass_properties.csv",
    "table1_20km.csv",
    "table2_50km.csv",
    "figure3_prms.csv",
    "figure4_operating_points.csv",
    "jsbsim_runs.csv",
    "montecarlo_runs.csv",
]
EXPECTED_FIGURES = [
    "figure3_prms.png",
    "figure4_mathieu.png",
    "jsbsim_beta.png",
    "montecarlo_summary/k_map.png",
    "trajectory_glide.png",
]


def test_paper_numbers_are_the_papers(shared_dir):
    """Every number of data/reference/paper_numbers.toml against the paper's own LaTeX source."""
    tex_path = shared_dir / "seed" / "wei_huang_mathieu_hsv.tex"
    if not tex_path.is_file():
        pytest.skip(f"the paper's source {tex_path} is not available (outside the clone; set HSV_SHARED_DIR)")
    tex = " ".join(tex_path.read_text().split())
    p = paper_numbers()
    assert "the peak $p_{rms}$ is about 140dB, achieved at $M=5$ and 10km height" in tex
    assert (p.peak_spl_db, p.peak_mach, p.peak_altitude_m) == (140.0, 5.0, 10000.0)
    assert r"$L_\beta=513.2\mathrm{N\cdot m/deg}$ and $N_\beta=469.6\mathrm{N\cdot m/deg}$" in tex
    assert r"$L_\beta=7.12\mathrm{N\cdot m/deg}$ and $N_\beta=6.51\mathrm{N\cdot m/deg}$" in tex
    assert p.L_beta_Nm_per_deg == (513.2, 7.12) and p.N_beta_Nm_per_deg == (469.6, 6.51)
    assert r"height 20km, $M_\infty$ 10 and $\alpha$ 0deg" in tex and r"height 50km, $M_\infty$ 10" in tex
    assert (p.altitudes_m, p.mach, p.alpha_deg) == ((20000.0, 50000.0), 10.0, 0.0)
    assert r"$\omega_f$ =1Hz, 10Hz and 100Hz" in tex and p.figure4_freqs_hz == (1.0, 10.0, 100.0)
    assert "two lateral surfaces (ABD and ACD)" in tex and p.figure3_surfaces == ("ABD", "ACD")


def test_paper_text_N_beta_matches_its_table():
    """The text's N_beta, L_beta (data file) agree with the central differences of the paper's
    Tables 1-2 (paper_tables.csv, read by prms.levels.paper_mathieu_reference) to the text's
    rounding (half a unit of its last digit: 469.6 -> 0.05, 6.51 -> 0.005): the two reference
    files are consistent."""
    from hsv_jsbsim.prms.levels import paper_mathieu_reference

    p = paper_numbers()
    ref = {r["altitude_m"]: r for r in paper_mathieu_reference()}
    half_unit = (0.05, 0.005)  # the text prints one decimal for Table 1, two for Table 2
    for i, alt in enumerate(p.altitudes_m):
        assert ref[alt]["N_beta_Nm_per_deg"] == pytest.approx(p.N_beta_Nm_per_deg[i], abs=half_unit[i])
        assert ref[alt]["L_beta_Nm_per_deg"] == pytest.approx(p.L_beta_Nm_per_deg[i], abs=half_unit[i])


@pytest.fixture(scope="module")
def report_dir(quick_reproduction):
    """The report of ``hsv reproduce --quick``, a real process made once (conftest.py; the README's
    example of tests/test_cli_examples.py is the same run): ``(out, stderr)``."""
    out, proc = quick_reproduction
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (out.parent / proc.stdout.strip().splitlines()[-1]).resolve() == (out / "report.md").resolve()
    return out, proc.stderr


@pytest.mark.slow
def test_every_stage_ran(report_dir):
    out, stderr = report_dir
    text = (out / "report.md").read_text()
    for n in range(1, 9):
        assert re.search(rf"^## {n}\. ", text, re.M), f"stage {n} missing from the report"
        assert f"[{n}/8]" in stderr and "done" in stderr, f"no progress line for stage {n}"


@pytest.mark.slow
def test_one_local_cluster_serves_the_whole_reproduction(report_dir):
    """Stage 5's runs and stage 6's Monte Carlo share the one cluster started with stage 1 (issue
    17): one line says it is ready, and the Monte Carlo started none of its own (no dashboard)."""
    _, stderr = report_dir
    ready = re.findall(r"^hsv reproduce: local Dask cluster of (\d+) workers? ready after ", stderr, re.M)
    assert len(ready) == 1, stderr
    assert "Dask dashboard" not in stderr


@pytest.mark.slow
def test_the_long_stages_show_their_steps(report_dir):
    """Stages 4-6 draw their steps with hsv_jsbsim.io.progress (a plain line per update here:
    stderr is a pipe), up to the full count; stdout held only the report's path (the fixture)."""
    _, stderr = report_dir
    for desc in (r"4\. Mathieu charts", r"5\. JSBSim runs", r"hsv mc run"):
        assert re.search(rf"^{desc}: 100% (\d+)/\1 ", stderr, re.M), f"no final progress line for {desc}"


@pytest.mark.slow
def test_tables_and_figures_exist(report_dir):
    out, _ = report_dir
    for name in EXPECTED_TABLES + EXPECTED_FIGURES:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= len(EXPECTED_FIGURES)


@pytest.mark.slow
def test_every_number_is_finite(report_dir):
    out, _ = report_dir
    text = (out / "report.md").read_text()
    assert not re.search(r"\b(nan|inf)\b", text, re.I), "a non-finite number in report.md"
    for name in EXPECTED_TABLES:
        frame = pd.read_csv(out / name)
        if name == "jsbsim_runs.csv":
            # every run has a 4-state prediction: the Floquet k, and for the broadband case the
            # small-noise Lyapunov exponent (LateralModel.small_noise_lyapunov, issue 18)
            assert np.isfinite(frame["k_lateral"]).all()
        if name == "figure4_operating_points.csv":
            # onset_scale is NaN where no scale up to the threshold file's onset_scale_max is
            # unstable; at 20 km, 1 Hz it exists (the paper's Mathieu chart has tongues there)
            at = frame[(frame["point"] == "20 km") & (frame["freq_hz"] == 1.0)]
            assert np.isfinite(at["onset_scale"]).all() and (at["onset_scale"] > 1.0).all()
            assert (frame["inside_tongue"] == (frame["k_floquet_log10_s"] > 1e-6)).all()
            frame = frame.drop(columns=["onset_scale", "tongue_number"])
        if name == "jsbsim_runs.csv":
            assert set(frame["k_verdict"]) <= {"growing", "decaying", "neutral", "undetermined"}
            assert (frame["k_ci_low"] <= frame["k_jsbsim"]).all() and (frame["k_jsbsim"] <= frame["k_ci_high"]).all()
        if name == "montecarlo_runs.csv":
            assert set(frame["mechanism"]) <= set(MECHANISMS)
            assert set(frame["mechanism_1dof"].dropna()) <= set(MECHANISMS)
        if "error" in frame:  # a text column, empty (read as NaN) for runs that did not fail
            frame = frame.drop(columns="error")
        numeric = frame.select_dtypes(include=[np.number])
        assert np.isfinite(numeric.to_numpy()).all(), f"non-finite value in {name}"


@pytest.mark.slow
def test_the_trajectory_stage_compares_every_window_it_judges(report_dir):
    """Stage 7 (issue 18): the glide's windows with their intervals, and verdicts that follow
    from its own table and the thresholds file, not fixed text."""
    out, _ = report_dir
    windows = pd.read_csv(out / "trajectory_windows.csv")
    along = pd.read_csv(out / "trajectory_glide.csv")
    assert len(along) > 100 and np.isfinite(along["k_forced_log10_per_s"]).all()
    segs = windows[windows["kind"] == "segment"]
    assert len(segs) >= 2, windows
    fitted = windows[np.isfinite(windows["k_jsbsim"])]
    assert (fitted["ci_lo"] <= fitted["k_jsbsim"]).all() and (fitted["k_jsbsim"] <= fitted["ci_hi"]).all()
    judged = fitted[fitted["slow"] & ~fitted["forced"]]
    tol = threshold("trajectory_k_rel_tol")
    agree = (judged["k_jsbsim"] - judged["k_pred_window"]).abs() <= np.maximum(
        tol * judged["k_pred_window"].abs(), (judged["ci_hi"] - judged["ci_lo"]) / 2
    )
    assert (agree == judged["agree"]).all()
    text = (out / "report.md").read_text()
    section = text.split("## 7. ", 1)[1].split("## 8. ", 1)[0]
    want = verdict(bool(agree.all())) if len(judged) else verdict(None)
    assert re.search(rf"within the window's interval, where the conditions vary slowly: \*\*{want}\*\*", section), (
        section
    )


@pytest.mark.slow
def test_html_renders(report_dir):
    """Every Markdown table of report.md is an HTML <table>, no literal asterisks, every figure embedded."""
    out, _ = report_dir
    md = (out / "report.md").read_text()
    n_tables = len(re.findall(r"^\| (?:--- \| )*--- \|$", md, re.M))
    page = check_page((out / "report.html").read_text(), n_tables)
    assert len(page.imgs) == md.count("![")


@pytest.mark.slow
def test_conclusions_are_computed(report_dir):
    """Conclusion 1 quotes the onset scale and the largest-k scale; conclusion 4 has the ratio
    and no verdict; every verdict word is bold, i.e. came from verdicts.verdict in the stage."""
    out, _ = report_dir
    text = (out / "report.md").read_text()
    concl = text[text.index("## 7.") :]
    first = concl[concl.index("1. *") : concl.index("2. *")]
    assert "**onset**" in first and "**largest k**" in first
    fourth = concl[concl.index("4. *") : concl.index("5. *")]
    assert "a/b = " in fourth and "**" not in fourth
    for word in ("holds", "does not hold", "undetermined"):
        assert len(re.findall(rf"\b{word}\b", concl)) == len(re.findall(rf"\*\*{word}\*\*", concl)) + len(
            re.findall(rf"'{word}'", concl)
        ), word  # bold (ours) or quoted (the estimator's)
