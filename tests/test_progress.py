"""Progress on long work (issue 15, item 5): the one implementation (hsv_jsbsim.io.progress) in
its line form, and ``hsv mathieu chart`` / ``hsv reproduce`` showing it on stderr, never on
stdout, with ``--quiet`` silencing it."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.io.progress import note, progress_callback


def test_callback_lines_reach_the_final_count_once():
    buf = io.StringIO()  # not a terminal: one plain line per update
    with progress_callback("work", unit="step", total=3, file=buf) as update:
        for i in range(1, 4):
            update(i, 3)
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("work:") and "0/3" in lines[0]
    assert [ln for ln in lines if "3/3" in ln] == [lines[-1]]  # the final count, on one line
    assert "\r" not in buf.getvalue()


def test_callback_follows_a_changed_total_and_disabled_prints_nothing():
    buf = io.StringIO()
    with progress_callback("work", total=2, file=buf) as update:
        update(1, 2)
        update(4, 5)  # the caller learnt the total on the way
    assert "4/5" in buf.getvalue().splitlines()[-1]  # the final state, on the new total
    quiet = io.StringIO()
    with progress_callback("work", total=2, enabled=False, file=quiet) as update:
        update(2, 2)
    assert quiet.getvalue() == ""


def test_note_is_one_line_or_nothing():
    buf = io.StringIO()
    note("[1/7] a stage ...", file=buf)
    note("never shown", enabled=False, file=buf)
    assert buf.getvalue() == "[1/7] a stage ...\n"


@pytest.mark.slow
def test_mathieu_chart_shows_progress_on_stderr_and_quiet_silences_it(tmp_path, capsys):
    small = ["mathieu", "chart", "--freq", "1", "10", "--n", "16", "--orders", "2"]
    assert cli.main([*small, "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert lines and all(ln.startswith("hsv mathieu chart:") for ln in lines), cap.err
    assert "4/4" in lines[-1] and "panel" in lines[-1]
    # stdout: the written files' paths, nothing else
    assert [Path(p).name for p in cap.out.split()] == [
        "mathieu_stability.png",
        "mathieu_chart_1hz.nc",
        "mathieu_chart_1hz_zoom.nc",
        "mathieu_chart_10hz.nc",
        "mathieu_chart_10hz_zoom.nc",
    ]
    assert cli.main([*small, "--quiet", "--out", str(tmp_path / "b")]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    assert len(cap.out.split()) == 5


def _fake_stage(ctx):
    """A stand-in for a long stage: three steps through ``ctx.steps``."""
    from hsv_jsbsim.report.document import Section

    with ctx.steps("fake work", 3, "step") as update:
        for i in range(1, 4):
            update(i, 3)
    return Section("1. Fake", f"progress {ctx.progress}")


def test_reproduce_progress_and_quiet(tmp_path, capsys, monkeypatch):
    """The wiring of ``hsv reproduce``'s progress (the real stages run in tests/test_reproduce.py):
    stage lines and the stages' bars on stderr, the report's path alone on stdout; ``--quiet``
    leaves stderr empty."""
    from hsv_jsbsim.report import reproduce

    monkeypatch.setattr(reproduce, "STAGES", [("1. Fake", _fake_stage)])
    assert cli.main(["reproduce", "--quick", "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    assert cap.out.strip() == str(tmp_path / "a" / "report.md")
    assert "[1/1] 1. Fake ..." in cap.err
    assert re.search(r"^\[1/1\] 1\. Fake: done \(\d+\.\d s\)$", cap.err, re.M), cap.err
    assert re.search(r"^fake work: 100% 3/3", cap.err, re.M), cap.err
    assert "progress True" in (tmp_path / "a" / "report.md").read_text()
    assert "fake work" not in (tmp_path / "a" / "report.md").read_text()
    assert cli.main(["reproduce", "--quick", "--quiet", "--out", str(tmp_path / "b")]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    assert cap.out.strip() == str(tmp_path / "b" / "report.md")
    assert "progress False" in (tmp_path / "b" / "report.md").read_text()
