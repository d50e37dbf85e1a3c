"""``run_trajectory`` and ``hsv trajectory`` (issue 18 item 1): the kicked glide in JSBSim beside its
no-kick baseline, on 30 s cuts; the command line on a recorded history (no JSBSim)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hsv_jsbsim
from hsv_jsbsim import cli
from hsv_jsbsim.jsbsim.history import load_history, save_history
from hsv_jsbsim.jsbsim.trajectory import baseline_script, run_trajectory
from hsv_jsbsim.stability import trajectory as tr

REPO = Path(__file__).resolve().parents[1]
GLIDE_KICKS = REPO / "scripts" / "htv2_like_glide_50km_to_20km_kicks.xml"


def test_baseline_script_by_name(tmp_path):
    a = tmp_path / "x_kicks.xml"
    b = tmp_path / "x.xml"
    c = tmp_path / "y.xml"
    for p in (a, b, c):
        p.write_text("<runscript/>")
    assert baseline_script(a) == b
    assert baseline_script(c) is None
    (tmp_path / "y_nokick.xml").write_text("<runscript/>")
    assert baseline_script(c) == tmp_path / "y_nokick.xml"
    assert baseline_script(GLIDE_KICKS) == REPO / "scripts" / "htv2_like_glide_50km_to_20km.xml"


def test_public_names():
    assert hsv_jsbsim.stability_along is tr.stability_along
    assert hsv_jsbsim.run_trajectory is run_trajectory


def test_a_broadband_run_and_its_baseline_share_one_drawn_seed():
    """Without a seed both runs get one drawn seed: the same noise, so before the first kick (3 s)
    the free response is exactly 0 (with a fresh seed each it was 1e-7..1e-6 deg, and the
    kicks' decays sank into that difference)."""
    run = run_trajectory(GLIDE_KICKS, {"model": "broadband", "scale": 100.0}, duration_s=3.5)
    seed = run.history.attrs["seed"]
    assert isinstance(seed, int) and run.baseline.attrs["seed"] == seed
    t = run.history["time_s"].to_numpy()
    before = t < 2.99
    diff = run.history["beta_deg"].to_numpy()[before] - run.baseline["beta_deg"].to_numpy()[before]
    assert before.sum() > 1000 and np.all(diff == 0.0)
    after = t > 3.1
    assert np.abs(run.history["beta_deg"].to_numpy()[after] - run.baseline["beta_deg"].to_numpy()[after]).max() > 1e-3


@pytest.mark.slow
def test_glide_kicks_first_30_s_agree_with_the_frozen_model():
    """The default vehicle from 50 km (k about -1.08 log10/s, a real least-stable root): every
    slowly varying window's JSBSim k within 10 % (or its interval) of the frozen-time kernel
    prediction, and each free segment's amplification within 0.2 decades."""
    run = run_trajectory(GLIDE_KICKS, {"model": "sine", "freq_hz": 1.0, "scale": 1.0}, duration_s=30.0)
    assert run.baseline is not None
    a = run.along.attrs
    assert a["baseline_script"].endswith("htv2_like_glide_50km_to_20km.xml")
    # the kicks are command changes (rudder command differs from the baseline's): forced spans
    kicks = [s for s in a["forced_spans"] if s[0] > 1.0]
    assert len(kicks) >= 3
    for s, t_kick in zip(kicks, (3.0, 11.0, 19.0), strict=False):
        assert s[0] <= t_kick + 0.02 and s[1] >= t_kick + 0.2
    w = run.windows
    seg = w[w["kind"] == "segment"]
    assert len(seg) >= 3
    judged = w[w["slow"] & ~w["forced"] & np.isfinite(w["k_jsbsim"])]
    assert len(judged) >= 10
    assert judged["agree"].all(), judged[["t0_s", "t1_s", "k_jsbsim", "k_pred_window", "status"]]
    full = seg[seg["t1_s"] - seg["t0_s"] > 3.0]  # the complete decays (the last is cut by the end)
    assert len(full) >= 3
    np.testing.assert_allclose(full["k_jsbsim"], full["k_pred_window"], rtol=0.01)
    assert np.all(np.abs(full["amp_meas_decades"] - full["amp_pred_decades"]) <= tr.AMP_TOL_DECADES)
    # the frozen model: the least-stable root is real here, k about -1.08
    fr = run.along
    late = fr[fr["time_s"] > 5.0]
    assert (late["lambda_slow_im_rad_s"] == 0).all()
    assert late["k_forced_log10_per_s"].between(-1.1, -1.05).all()
    assert (late["mechanism"] == "stable").all()
    assert a["k_forced_method"] == "floquet 4-state"


def _synthetic_history(path):
    from hsv_jsbsim.stability.lateral import linear_model

    model = linear_model("htv2_like", 10.0, 30000.0, 2.0, "full")
    lam = np.linalg.eigvals(model.A0)
    ls = lam[np.argmax(lam.real)]
    t = np.arange(0.0, 8.0, 0.01)
    n = t.size
    df = pd.DataFrame(
        {
            "time_s": t,
            "beta_deg": 0.1 * np.real(np.exp(ls * t)),
            "mach": np.full(n, 10.0),
            "altitude_m": np.full(n, 30000.0),
            "alpha_deg": np.full(n, 2.0),
            "phi_deg": np.zeros(n),
            "elevator_pos_deg": np.zeros(n),
            "qbar_Pa": np.full(n, float(model.derivatives["qbar_Pa"])),
            "surfaces_at_stop": np.zeros(n),
        }
    )
    df.attrs = {"aircraft": "htv2_like", "fluctuation": None, "diverged": False, "diverged_time_s": None}
    save_history(df, path)
    return ls.real / math.log(10.0)


def test_cli_on_a_recorded_history(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    hist = tmp_path / "run.parquet"
    k0 = _synthetic_history(hist)
    out, wcsv, fig = tmp_path / "traj.parquet", tmp_path / "w.csv", tmp_path / "traj.png"
    argv = ["trajectory", "none.xml", "--history", str(hist), "--baseline", "none", "--segments", "0.5", "6"]
    argv += ["--sample", "0.2", "--out", str(out), "--windows-out", str(wcsv), "--figure", str(fig)]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "segment" in text and "integrated amplification" in text and "agree" in text
    back = load_history(out)
    assert {"k_forced_log10_per_s", "mechanism", "eps_adiabatic", "window_id"} <= set(back.columns)
    w = pd.read_csv(wcsv)
    seg = w[w["kind"] == "segment"].iloc[0]
    assert seg["k_jsbsim"] == pytest.approx(k0, rel=0.01)
    assert len(back.attrs["windows"]) == len(w)
    assert fig.stat().st_size > 10_000


@pytest.mark.slow
def test_a_run_with_no_free_segment_gives_the_predictions_only(tmp_path, capsys, monkeypatch):
    """A run that ends before its first kick (3 s) has no free decay: the command says so in one
    line and writes the frozen-time predictions, with an empty window table (it was a traceback)."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    out, wcsv, fig = tmp_path / "traj.csv", tmp_path / "w.csv", tmp_path / "traj.png"
    argv = ["trajectory", str(GLIDE_KICKS), "--duration", "2", "--fluctuation", "sine", "--freq", "1"]
    assert cli.main([*argv, "--out", str(out), "--windows-out", str(wcsv), "--figure", str(fig)]) == 0
    assert "no free segment was fitted" in capsys.readouterr().out
    back = load_history(out)
    assert len(back) >= 15 and np.isfinite(back["k_forced_log10_per_s"]).any()
    assert back.attrs["summary"]["n_segments"] == 0 and back.attrs["windows"] == []
    assert len(pd.read_csv(wcsv)) == 0 and fig.stat().st_size > 10_000


def test_cli_user_errors(tmp_path, capsys):
    hist = tmp_path / "run.parquet"
    _synthetic_history(hist)
    base = ["trajectory", "none.xml", "--history", str(hist), "--baseline", "none"]
    assert cli.main([*base, "--segments", "0.5"]) == 2
    assert "pairs" in capsys.readouterr().err
    assert cli.main([*base, "--windows-out", str(tmp_path / "w.parquet")]) == 2
    assert cli.main([*base, "--sample", "0"]) == 2
    assert cli.main(["trajectory", str(tmp_path / "missing.xml")]) == 2
    assert "no JSBSim script" in capsys.readouterr().err


@pytest.mark.slow
def test_the_whole_glide_meets_issue_18():
    """The issue's done-when on the whole 110-s glide (14 kicks): where the conditions vary
    slowly every window's JSBSim k agrees with the frozen-time prediction (10 % or its interval)
    and every segment's amplification within 0.2 decades; each segment that misses by more is
    one the output marks 'slow variation fails'; and to first order (frozen k + adiabatic
    correction) the integrated amplification over the run is within 0.2 decades."""
    run = run_trajectory(GLIDE_KICKS, {"model": "sine", "freq_hz": 1.0, "scale": 1.0}, seed=1)
    w = run.windows
    judged = w[~w["forced"] & np.isfinite(w["k_jsbsim"])]
    slow = judged[judged["slow"]]
    assert len(slow) >= 40 and slow["agree"].all()
    seg = judged[judged["kind"] == "segment"]
    assert len(seg) >= 12
    miss = (seg["amp_meas_decades"] - seg["amp_pred_decades"]).abs() > 0.2
    assert miss.any()  # the comparison can fail: the frozen k alone misses where eigenvectors turn
    assert not seg.loc[miss, "slow"].any(), seg.loc[miss, ["t0_s", "t1_s", "status"]]
    assert seg.loc[miss, "status"].str.startswith("slow variation fails").all()
    s = run.summary
    assert s["amp_adiabatic_agree"] and abs(s["amp_diff_adiabatic_decades"]) <= 0.2, s
    assert s["amp_slow_max_segment_diff_decades"] <= 0.2, s
    assert any("least-stable mode's amplitude" in n for n in run.along.attrs["notes"])
