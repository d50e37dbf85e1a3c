"""Every ``hsv ...`` example the user can read runs (issue 15 item 5): the usage lines of the
command modules' docstrings, the help texts and descriptions, docs/cli.md and README.md.

Each example runs through :func:`hsv_jsbsim.cli.main` in its own temporary folder that holds
links to the repository's ``data/``, ``aircraft/`` and ``scripts/`` (so the relative paths of
the examples resolve), and must exit with status 0.  A synopsis is made runnable by a fixed
rule (:func:`runnable`): an optional ``[...]`` group is kept when it is concrete and dropped when
it holds a choice (``a|b``), an ellipsis or a placeholder; placeholders (``DIR``, ``FILE.nc``,
``STUDY.toml`` ...) are replaced by :data:`PLACEHOLDERS`.  An example whose input is the output
of another example (``hsv plot run.parquet``) first runs the one that writes it
(:data:`PREREQUISITES`).

Work is not done twice: an example that is a prerequisite runs once as such; the examples of
the smoke study's run keep to one xdist worker; ``hsv reproduce --quick`` (and an example with
its arguments but another ``--out``) is the real ``hsv`` process that tests/test_reproduce.py
checks (conftest's ``quick_reproduction``).
"""

from __future__ import annotations

import argparse
import ast
import functools
import os
import re
import shlex
import shutil
from pathlib import Path

import pytest

from conftest import link_repository
from hsv_jsbsim import cli

REPO = Path(__file__).resolve().parents[1]

#: Placeholder -> what the example runs with.
PLACEHOLDERS = {
    "scripts/FILE.xml": "scripts/htv2_like_20km_mach10_yaw_kick.xml",
    "FILE.nc": "aero.nc",
    "FILE.png": "fig.png",
    "STUDY.toml": "data/studies/smoke.toml",
    "TARGETS.toml": "data/vehicles/targets/paper_tables.toml",
    "VEHICLE.toml": "fit.toml",
    "NAME_OR_PATH": "htv2_like",
    "DIR2": "out_dir2",
    "DIR": "out_dir",
    "ID": "0",
    "V": "htv2_like",
    "/tmp/hsv": "hsv_root",
}

#: An example as written -> the command the test runs instead, only where the example itself
#: takes too long for the suite (each says why); the option it shows is still exercised.
TOO_SLOW = {
    # the full reproduction takes about a minute; --quick runs the same stages on coarse grids
    "hsv reproduce": "hsv reproduce --quick",
    "hsv reproduce --out out_dir --quick --vehicle htv2_like --quiet": None,  # already quick
    # the default database grid (21 x 31 x 21 with the rudder axis) takes minutes: a small grid
    "hsv aero build --out aero.nc --rudder=-20:20:10": (
        "hsv aero build --out aero.nc --mach 8:10:2 --alpha 0:2:2 --beta=-2:2:2 --rudder=-20:20:20"
    ),
    # the default maps (41 x 41 and 21 x 41 points at three frequencies, then the gain search on
    # each) take about a minute: the same frequencies on 5-point axes
    "hsv lateral yaw-damper --freq 1 10 100 --out out_dir": (
        "hsv lateral yaw-damper --freq 1 10 100 --out out_dir --n-alt 5 --n-scale 5 --n-mach 5"
    ),
    "hsv lateral chart --freq 1 10 100 --out out_dir --mach 10 --map-scale 1": (
        "hsv lateral chart --freq 1 10 100 --out out_dir --mach 10 --map-scale 1 --n-alt 5 --n-scale 5 --n-mach 5"
    ),
    "hsv aero build --out aero.nc": "hsv aero build --out aero.nc --mach 8:10:2 --alpha 0:2:2 --beta=-2:2:2",
}

#: Examples that read a file another example writes: run the writer first (a short form of it)
#: -> (the writer, the name the example reads its output under).  The writer's output is the
#: last word of its command line; it is made once per session and copied in under that name.
SMOKE_RUN = "hsv mc run data/studies/smoke.toml --out mc_smoke"
PREREQUISITES = {
    "run.parquet": ("hsv simulate --duration 1 --out run.parquet", "run.parquet"),
    "mc_smoke": (SMOKE_RUN, "mc_smoke"),
    "out_dir --out out_dir2": (SMOKE_RUN, "out_dir"),
    # "continue a study already in DIR": the smoke study's store, complete (nothing left to run)
    "smoke.toml --out out_dir --resume": (SMOKE_RUN, "out_dir"),
}

#: The README's ``hsv reproduce --quick`` is the real process that tests/test_reproduce.py checks
#: (conftest's ``quick_reproduction``, made once in the ``test_reproduce`` xdist group); so is an
#: example whose arguments are the same but for ``--out`` (the test checks that they are).
QUICK_REPRODUCTION = "hsv reproduce --quick"
SAME_RUN_AS_QUICK_REPRODUCTION = (QUICK_REPRODUCTION, "hsv reproduce --out out_dir --quick")
#: The examples that read or are the smoke study's run share one worker (an xdist group), so
#: that the run is made once.
SMOKE_GROUP = "cli_examples_mc_smoke"

#: Examples that take more than a few seconds (marked slow).
SLOW_WORDS = (
    "reproduce",
    "simulate",
    "hsv run",
    "hsv trajectory",
    "mc ",
    "chart",
    "mechanism",
    "yaw-damper",
    "aero build",
    "build-aircraft",
    "vehicle fit",
    "export",
    "prms plot",
)

_PLACEHOLDER_TOKEN = re.compile(r"\b[A-Z][A-Z0-9_]*(?::[A-Z]+)?\b")


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """The ``hsv`` parser, built once for the collection (it is only read: about 0.1 s each)."""
    return cli.build_parser()


def _has_arguments(tokens) -> bool:
    """True if ``tokens`` (after ``hsv``) hold more than a path of command and subcommand names."""
    parser = _parser()
    for tok in tokens:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if subs and tok in subs[0].choices:
            parser = subs[0].choices[tok]
            continue
        return True
    return False


def runnable(synopsis: str) -> str | None:
    """A synopsis as a command line, or None if it is not an example (a bare command name, a
    list ``a / b``, an ellipsis outside an optional group)."""
    text = " ".join(synopsis.split())
    if " / " in text or text.startswith("hsv COMMAND"):
        return None

    def group(m):
        inner = m.group(1)
        if "|" in inner or "..." in inner:
            return ""
        for k, v in PLACEHOLDERS.items():
            inner = inner.replace(k, v)
        return "" if _PLACEHOLDER_TOKEN.search(inner) else inner

    text = re.sub(r"\[([^\[\]]*)\]", group, text)
    text = re.sub(r"\s\.\.\.$", "", text)  # "[--opt 1] ...": more options may follow
    if "..." in text:  # "hsv ... > out": prose, not an example
        return None
    for k, v in sorted(PLACEHOLDERS.items(), key=lambda kv: -len(kv[0])):
        text = re.sub(rf"(?<![\w/.-]){re.escape(k)}(?![\w.-])", v, text)
    text = " ".join(text.split())
    if "..." in text or _PLACEHOLDER_TOKEN.search(text.replace("--", " ")):
        return None
    if not _has_arguments(shlex.split(text)[1:]):
        return None  # a bare command name in prose ("hsv mc run")
    return text


def _docstring_examples():
    for f in sorted((REPO / "hsv_jsbsim" / "commands").glob("*.py")):
        doc = ast.get_docstring(ast.parse(f.read_text())) or ""
        for m in re.finditer(r"``(hsv [^`]*)``|^\s*(hsv .*)$", doc, re.M):
            yield f"{f.name} docstring", m.group(1) or m.group(2)


def _help_examples():
    def walk(p):
        yield p
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    yield from walk(sub)

    for p in walk(cli.build_parser()):
        texts = [p.description or ""] + [a.help or "" for a in p._actions if isinstance(a.help, str)]
        for t in texts:
            for m in re.finditer(r"\bhsv (?:[a-z][\w-]* )+[^;)]*?(?=[;)]|: |$)", t):
                if re.search(r"--\w|\.xml|\.toml", m.group(0)):
                    yield f"{p.prog} help", m.group(0)


def _markdown_examples(name):
    text = (REPO / name).read_text()
    for block in re.findall(r"```[^\n]*\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = line.split("#")[0].strip()
            if " && " in line:
                line = line.split(" && ")[-1]
            if line.startswith("hsv "):
                yield f"{name} code", line
    for m in re.finditer(r"`(hsv [^`]+)`", re.sub(r"```.*?```", "", text, flags=re.S)):
        yield f"{name} text", m.group(1)


def collect():
    seen = {}
    sources = [
        *_docstring_examples(),
        *_help_examples(),
        *_markdown_examples("README.md"),
        *_markdown_examples("docs/cli.md"),
    ]
    for where, synopsis in sources:
        cmd = runnable(synopsis)
        if cmd is None:
            continue
        cmd = TOO_SLOW.get(cmd) or cmd
        seen.setdefault(cmd, where)
    return seen


EXAMPLES = collect()


def _params():
    for cmd, where in EXAMPLES.items():
        marks = [pytest.mark.slow] if any(w in cmd for w in SLOW_WORDS) else []
        if cmd in SAME_RUN_AS_QUICK_REPRODUCTION:
            marks.append(pytest.mark.xdist_group("test_reproduce"))
        elif cmd == SMOKE_RUN or any(needs in cmd and w == SMOKE_RUN for needs, (w, _) in PREREQUISITES.items()):
            marks.append(pytest.mark.xdist_group(SMOKE_GROUP))
        yield pytest.param(cmd, id=f"{where}: {cmd}", marks=marks)


def _arguments_but_out(cmd: str) -> dict:
    """The parsed arguments of ``cmd`` without ``--out``."""
    args = vars(_parser().parse_args(shlex.split(cmd)[1:]))
    args.pop("out")
    return args


def _run(cmd: str) -> int:
    argv = shlex.split(cmd)
    assert argv[0] == "hsv"
    try:
        return cli.main(argv[1:])
    except SystemExit as exc:  # --help
        return int(exc.code or 0)


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    link_repository(tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


@pytest.fixture(scope="session")
def prerequisite_outputs(tmp_path_factory):
    """What a prerequisite writes, made once per session (``hsv mc run`` of the smoke study is
    the input of several examples): writer command -> the folder it ran in.  The example's own
    command still runs in its own folder, on a copy of these outputs."""
    made: dict[str, Path] = {}

    def outputs_of(writer: str, capsys) -> Path:
        if writer not in made:
            folder = tmp_path_factory.mktemp("prerequisite")
            link_repository(folder)
            cwd = Path.cwd()
            os.chdir(folder)
            try:
                status = _run(writer)
            finally:
                os.chdir(cwd)
            assert status == 0, f"prerequisite {writer!r} failed:\n{capsys.readouterr().err}"
            made[writer] = folder
        return made[writer]

    return outputs_of


def test_examples_are_found():
    """The collection finds the examples of every source (a test that runs none proves nothing)."""
    wheres = {w.split(" ")[0] for w in EXAMPLES.values()}
    assert {"README.md", "lateral.py", "simulate.py", "mathieu.py", "aero.py"} <= wheres
    assert "hsv run scripts/htv2_like_20km_mach10_yaw_kick.xml --fluctuation sine --freq 1 --out kick.csv" in EXAMPLES
    assert not [c for c in EXAMPLES if "htv2_20km_yaw_kick" in c]
    # the --quiet of the commands with progress on long work runs in a documented example
    for command in ("hsv reproduce", "hsv mathieu chart"):
        assert [c for c in EXAMPLES if c.startswith(command) and "--quiet" in c], command


def test_runnable_rule():
    assert runnable("hsv mc summarize DIR [--out DIR2]") == "hsv mc summarize out_dir --out out_dir2"
    assert (
        runnable("hsv lateral mechanism [--out DIR] [--freq HZ --scale S] [--no-trim]")
        == "hsv lateral mechanism --out out_dir --no-trim"
    )
    assert runnable("hsv aero table / build / mathieu") is None
    assert runnable("hsv geometry") is None


@pytest.mark.parametrize("cmd", list(_params()))
def test_example_runs(cmd, workdir, capsys, prerequisite_outputs, request):
    if cmd in SAME_RUN_AS_QUICK_REPRODUCTION:  # the real process that tests/test_reproduce.py checks
        assert _arguments_but_out(cmd) == _arguments_but_out(QUICK_REPRODUCTION)
        _, proc = request.getfixturevalue("quick_reproduction")
        assert proc.returncode == 0, f"{cmd!r} exited with {proc.returncode}:\n{proc.stderr[-3000:]}"
        return
    if cmd in (w for w, _ in PREREQUISITES.values()):  # the example is a prerequisite: made once
        prerequisite_outputs(cmd, capsys)
        return
    for needs, (writer, name) in PREREQUISITES.items():
        if needs in cmd and writer != cmd:
            written = prerequisite_outputs(writer, capsys) / shlex.split(writer)[-1]
            (shutil.copytree if written.is_dir() else shutil.copy2)(written, workdir / name)
    status = _run(cmd)
    assert status == 0, f"{cmd!r} exited with {status}:\n{capsys.readouterr().err[-3000:]}"
