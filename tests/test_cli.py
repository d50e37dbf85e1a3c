"""What the ``hsv`` command shows on failure (issue 12 item 5): a user error is one line on
stderr and exit status 2; a bug (any other exception) is a traceback, a line asking to report
it, and exit status 1."""

import errno
import os
import subprocess
import sys

import pytest

from hsv_jsbsim import cli
from hsv_jsbsim.errors import InputError


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert lines[0].startswith("hsv: error: ")
    assert "Traceback" not in err
    return lines[0]


def test_bad_range_is_one_line_exit_2(capsys):
    assert cli.main(["aero", "table", "--beta=-5:x:1"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "--beta" in line and "-5:x:1" in line


def test_missing_vehicle_file_is_one_line_exit_2(tmp_path, capsys):
    missing = tmp_path / "no_such_vehicle.toml"
    assert cli.main(["geometry", "--vehicle", str(missing)]) == 2
    _one_error_line(capsys.readouterr().err)


def test_out_is_a_file_is_one_line_exit_2(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    assert cli.main(["reproduce", "--quick", "--out", str(f)]) == 2
    assert str(f) in _one_error_line(capsys.readouterr().err)


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder nothing can be written into: a read-only tmpfs mount as root (permissions do
    not stop root), else a chmod 0o555 folder."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() == 0:
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro", "tmpfs", str(d)], capture_output=True, text=True)
        if proc.returncode != 0:
            pytest.skip(f"running as root but cannot mount a read-only tmpfs: {proc.stderr.strip()}")
        try:
            yield d
        finally:
            subprocess.run(["umount", str(d)], check=False)
    else:
        d.chmod(0o555)
        try:
            (d / "probe").write_text("x")
        except PermissionError:
            pass
        else:
            pytest.skip("chmod 0o555 does not stop writes on this file system")
        try:
            yield d
        finally:
            d.chmod(0o755)


def test_read_only_output_folder_is_one_line_exit_2(read_only_dir, capsys):
    out = read_only_dir / "report"
    assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(out) in line or str(read_only_dir) in line


@pytest.mark.parametrize("code", [errno.EROFS, errno.ENOSPC])
def test_read_only_or_full_disk_errno_is_user_error(monkeypatch, capsys, code):
    def boom(args):
        raise OSError(code, os.strerror(code), "/some/out/file.nc")

    _patch_command(monkeypatch, "geometry", boom)
    assert cli.main(["geometry"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert os.strerror(code) in line and "/some/out/file.nc" in line


def _patch_command(monkeypatch, name, func):
    """Make the ``hsv NAME`` command call ``func`` instead of its handler."""
    real = cli.build_parser

    def build():
        parser = real()
        sub = next(a for a in parser._actions if a.dest == "command")
        sub.choices[name].set_defaults(func=func)
        return parser

    monkeypatch.setattr(cli, "build_parser", build)


@pytest.mark.parametrize(
    "exc",
    [
        ValueError("operands could not be broadcast together"),
        ZeroDivisionError("float division by zero"),
        OSError(errno.EIO, "Input/output error"),
    ],
)
def test_a_bug_shows_its_traceback_exit_1(monkeypatch, capsys, exc):
    def buggy(args):
        raise exc

    _patch_command(monkeypatch, "geometry", buggy)
    assert cli.main(["geometry"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err
    assert f"{type(exc).__name__}: " in err and "in buggy" in err
    assert "bug" in err.splitlines()[-1] and "report" in err.splitlines()[-1]


def test_input_error_from_a_command_is_one_line(monkeypatch, capsys):
    def bad_input(args):
        raise InputError("altitude_m 1e9 is above the atmosphere model's 86 km")

    _patch_command(monkeypatch, "geometry", bad_input)
    assert cli.main(["geometry"]) == 2
    assert (
        _one_error_line(capsys.readouterr().err) == "hsv: error: altitude_m 1e9 is above the atmosphere model's 86 km"
    )


def test_keyboard_interrupt_exit_130(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    _patch_command(monkeypatch, "geometry", interrupted)
    assert cli.main(["geometry"]) == 130
    assert capsys.readouterr().err.strip() == "hsv: interrupted"


HEAVY = ("matplotlib", "jsbsim", "dask", "distributed", "xarray", "scipy", "pandas", "trimesh")


@pytest.mark.parametrize(
    "name",
    [
        "reproduce",
        "geometry",
        "aero",
        "prms",
        "mathieu",
        "build_aircraft",
        "lateral",
        "simulate",
        "trajectory",
    ],
)
def test_registering_a_command_imports_no_heavy_library(name):
    """``hsv --help`` registers every command: registering one must not import a heavy library
    (each of them costs 0.1-0.6 s; the library is imported inside the command's handler)."""
    code = (
        "import argparse, sys, importlib\n"
        f"m = importlib.import_module('hsv_jsbsim.commands.{name}')\n"
        "m.register(argparse.ArgumentParser().add_subparsers())\n"
        f"print(','.join(sorted(h for h in {HEAVY!r} if h in sys.modules)))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "", f"registering hsv {name} imports {proc.stdout.strip()}"


def test_default_vehicle_name_is_the_vehicle_modules():
    """commands._common names the default vehicle without importing vehicle.geometry; the two
    names must be the same vehicle."""
    from hsv_jsbsim.commands import _common
    from hsv_jsbsim.vehicle import geometry

    assert _common.DEFAULT_VEHICLE == geometry.DEFAULT_VEHICLE


@pytest.mark.parametrize(
    "text, expected",
    [("-5:5:2.5", [-5.0, -2.5, 0.0, 2.5, 5.0]), ("1:3", [1.0, 2.0, 3.0]), ("3, 1,2", [3.0, 1.0, 2.0]), ("7", [7.0])],
)
def test_parse_range(text, expected):
    from hsv_jsbsim.commands._common import parse_range

    assert parse_range(text, "--x").tolist() == expected


@pytest.mark.parametrize("text", ["1:2:3:4", "5:1", "0:1:0", "0:inf:1", "x", ",", "1:b"])
def test_parse_range_rejects_with_input_error(text):
    from hsv_jsbsim.commands._common import parse_range

    with pytest.raises(InputError, match="--x"):
        parse_range(text, "--x")


@pytest.mark.slow
def test_lateral_chart_writes_figure_table_and_dataset(tmp_path, capsys):
    """``hsv lateral chart`` computes the maps once, draws them and writes their table: the
    disagreement it prints is the share of ``disagree`` rows in the CSV."""
    import pandas as pd

    out = tmp_path / "maps"
    assert (
        cli.main(
            ["lateral", "chart", "--freq", "1", "--n-alt", "3", "--n-scale", "3", "--n-mach", "3", "--out", str(out)]
        )
        == 0
    )
    printed = capsys.readouterr().out
    for name in ("lateral_maps_1Hz.png", "lateral_maps.csv", "lateral_maps.nc"):
        assert (out / name).stat().st_size > 0
    table = pd.read_csv(out / "lateral_maps.csv")
    for tag, name in (("altitude-scale", "altitude x scale"), ("mach-altitude", "Mach x altitude")):
        assert tag in set(table["map"])
        share = 100 * table.loc[table["map"] == tag, "disagree"].astype(bool).mean()
        assert f"{name}:" in printed and f"disagree on {share:.1f} % of the map" in printed


def test_lateral_chart_out_is_a_file_fails_before_computing(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert cli.main(["lateral", "chart", "--out", str(f)]) == 2
    assert "exists and is not a folder" in _one_error_line(capsys.readouterr().err)


# --- conventions (issue 15 item 5) -------------------------------------------------------------

import argparse  # noqa: E402
import re  # noqa: E402
from pathlib import Path  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
#: reST / Markdown markup that must not leak into a help text or description.
MARKUP = re.compile(r"``|:(?:func|mod|class|data|meth|attr|ref):`|\*\*|\]\(")


def _parsers(parser, path=("hsv",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def _visible_actions(parser):
    for a in parser._actions:
        if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)) or a.help is argparse.SUPPRESS:
            continue
        yield a


def test_every_option_of_every_command_has_help():
    missing = [
        (" ".join(path), a.option_strings or a.dest)
        for path, p in _parsers(cli.build_parser())
        for a in _visible_actions(p)
        if not (a.help or "").strip()
    ]
    assert missing == []


def test_the_walk_sees_every_command():
    names = {path for path, _ in _parsers(cli.build_parser())}
    assert {("hsv", "lateral", "yaw-damper-check"), ("hsv", "mc", "one"), ("hsv", "run")} <= names


def test_no_markup_in_help_or_descriptions():
    leaks = []
    for path, p in _parsers(cli.build_parser()):
        texts = [p.description or ""] + [a.help or "" for a in _visible_actions(p)]
        for sub in (a for a in p._actions if isinstance(a, argparse._SubParsersAction)):
            texts += [c.help or "" for c in sub._choices_actions]
        leaks += [(" ".join(path), t) for t in texts if MARKUP.search(t)]
    assert leaks == []


def test_plain_strips_rest_roles():
    from hsv_jsbsim.commands._common import plain

    assert plain("see :func:`~a.b.c` and ``x = 1``") == "see a.b.c and x = 1"


@pytest.mark.parametrize(
    "old, new, km, dest",
    [
        ("--altitude-km", "--altitude", 30.0, "altitude"),
    ],
)
def test_lateral_k_km_alias_is_deprecated_but_works(old, new, km, dest, capsys):
    parser = cli.build_parser()
    args = parser.parse_args(["lateral", "k", "--freq", "1", old, str(km)])
    assert getattr(args, dest) == km * 1000.0
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "deprecated" in err and new in err
    assert parser.parse_args(["lateral", "k", "--freq", "1", new, "30000"]).altitude == 30000.0
    assert parser.parse_args(["lateral", "k", "--freq", "1"]).altitude == 20000.0


@pytest.mark.parametrize("cmd", ["chart", "mechanism", "yaw-damper"])
def test_lateral_altitude_range_in_metres(cmd, capsys):
    parser = cli.build_parser()
    a = parser.parse_args(["lateral", cmd])
    assert (a.alt_min, a.alt_max) == (20000.0, 60000.0)
    a = parser.parse_args(["lateral", cmd, "--alt-min-km", "25", "--alt-max", "45000"])
    assert (a.alt_min, a.alt_max) == (25000.0, 45000.0)
    assert "--alt-min-km is deprecated" in capsys.readouterr().err
    help_text = (
        parser._subparsers._group_actions[0].choices["lateral"]._subparsers._group_actions[0].choices[cmd].format_help()
    )
    assert "-km" not in help_text


def test_lateral_k_metres_equals_deprecated_km(capsys):
    assert cli.main(["lateral", "k", "--freq", "1", "--altitude", "30000"]) == 0
    metres = capsys.readouterr().out.splitlines()[-1]
    assert cli.main(["lateral", "k", "--freq", "1", "--altitude-km", "30"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == metres


def _hsv(*argv, cwd=REPO):
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    env.pop("JSBSIM_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "hsv_jsbsim", *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow
def test_run_prints_no_jsbsim_banner_unless_verbose():
    script = "scripts/htv2_like_20km_mach10_yaw_kick.xml"
    quiet = _hsv("run", script, "--duration", "0.5")
    assert quiet.returncode == 0, quiet.stderr
    assert "run:" in quiet.stdout
    assert not [ln for ln in quiet.stdout.splitlines() if "JSBSim" in ln and "k JSBSim" not in ln]
    loud = _hsv("run", script, "--duration", "0.5", "--verbose")
    assert loud.returncode == 0, loud.stderr
    assert "JSBSim startup beginning" in loud.stdout + loud.stderr


@pytest.mark.slow
def test_lateral_chart_shows_progress_and_quiet_silences_it(tmp_path, capsys):
    small = ["--freq", "1", "10", "--n-alt", "2", "--n-scale", "2", "--n-mach", "2"]
    assert cli.main(["lateral", "chart", *small, "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "lateral maps" in err and "2/2" in err
    assert cli.main(["lateral", "chart", *small, "--quiet", "--out", str(tmp_path / "b")]) == 0
    assert "lateral maps" not in capsys.readouterr().err


def test_lateral_maps_one_frequency_at_a_time_equal_the_library_call():
    """The command computes the maps one frequency at a time (for its progress): the same Dataset
    as :func:`hsv_jsbsim.stability.lateral.stability_maps` over all frequencies at once."""
    import xarray as xr

    from hsv_jsbsim.commands import lateral as cmd
    from hsv_jsbsim.stability import lateral
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    args = cli.build_parser().parse_args(
        ["lateral", "chart", "--freq", "1", "10", "--n-alt", "2", "--n-scale", "2", "--n-mach", "2", "--quiet"]
    )
    veh = load_vehicle("htv2_like")
    kw = cmd._maps_kw(args)
    xr.testing.assert_identical(cmd._stability_maps(veh, args, kw), lateral.stability_maps(veh, [1.0, 10.0], **kw))


GC_CALLBACK_SIGNAL = """
import gc, os, signal, time
from hsv_jsbsim import cli

fired = []


def callback(phase, info):  # a SIGTERM that lands inside a GC callback, as distributed's has
    if phase == "start" and not fired:
        fired.append(1)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)


gc.callbacks.append(callback)


def work(argv):
    gc.collect()
    t0 = time.monotonic()
    while time.monotonic() - t0 < 5.0:
        time.sleep(0.01)
    return 0


cli._main = work
print("status", cli.main([]))
"""


def test_a_signal_inside_a_gc_callback_is_not_swallowed():
    """Python swallows an exception raised in a garbage-collector callback ("Exception ignored
    in"): a SIGTERM that landed in distributed's GC diagnosis let ``hsv reproduce`` run to its
    end with status 0.  The handler sees the callback and delivers the signal again after it."""
    proc = subprocess.run([sys.executable, "-c", GC_CALLBACK_SIGNAL], capture_output=True, text=True, timeout=60)
    assert "status 143" in proc.stdout, proc.stdout + proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "hsv: terminated", proc.stderr
    assert "Exception ignored" not in proc.stderr, proc.stderr
