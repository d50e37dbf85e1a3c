"""Run every code block of the tutorial pages (``python -m pytest docs/tutorials``).

One test per page (``docs/tutorials/*.md``).  The page's blocks run in order, in one scratch
folder (with ``data/``, ``aircraft/`` and ``scripts/`` of the repository linked into it, so the
paths on the pages are the README's) and one Python namespace:

* a ```` ```pycon ```` block is a doctest: every ``>>>`` statement runs and its printed output
  must match the lines below it (``...`` matches anything, whitespace is normalised);
* a ```` ```console ```` block holds ``$ hsv ...`` commands: each runs in this process through
  :func:`hsv_jsbsim.cli.main` (the ``hsv`` entry point, without a new interpreter's start-up),
  must exit 0, and the lines under it, if any, must match its standard output as a doctest
  would.

* a ```` ```{code-block} toml ```` (or any other language) with ``:caption: NAME`` is a file
  the page shows: it is written to ``NAME`` in the scratch folder for the blocks after it.

* a ```` ```python ```` block runs as a script in the page's namespace (it must not raise).

Other blocks (``text``) are shown, not run.  A command other than ``hsv`` on a
``console`` line fails the test, so a page cannot show a command that does not run.
"""

from __future__ import annotations

import contextlib
import doctest
import io
import os
import re
import shlex
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LINKED = ("data", "aircraft", "scripts")
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
FENCE = re.compile(r"^```(?P<info>[^\n`]*)\n(?P<body>.*?)^```\s*$", re.M | re.S)
OPTION = re.compile(r"^:(?P<name>[\w-]+):\s*(?P<value>.*)$")


def pytest_collect_file(parent, file_path):
    if file_path.suffix == ".md" and file_path.parent == Path(__file__).parent:
        return TutorialPage.from_parent(parent, path=file_path)
    return None


class TutorialPage(pytest.File):
    def collect(self):
        yield TutorialItem.from_parent(self, name=self.path.stem)


class TutorialFailure(Exception):
    pass


def blocks(text: str):
    """(language, body, options, line number of the body) of every fenced block of a page.

    ```` ```pycon ```` gives ("pycon", body, {}); a MyST directive ```` ```{code-block} toml ````
    gives ("toml", body without its ``:name: value`` option lines, the options).
    """
    for m in FENCE.finditer(text):
        info, body = m.group("info").strip(), m.group("body")
        options = {}
        if info.startswith("{code-block}"):
            info = info[len("{code-block}") :].strip()
            lines = body.splitlines(keepends=True)
            while lines and OPTION.match(lines[0].strip()):
                opt = OPTION.match(lines.pop(0).strip())
                options[opt.group("name")] = opt.group("value")
            body = "".join(lines).lstrip("\n")
        lang = info.split()[0] if info else ""
        yield lang, body, options, text.count("\n", 0, m.start("body")) + 1


def console_commands(body: str):
    """(argv, expected output) of every ``$ hsv ...`` line of a console block."""
    command, expected = None, []
    lines = iter(body.splitlines())
    for line in lines:
        if line.startswith("$ "):
            while line.endswith("\\"):  # a command continued on the next line
                line = line[:-1] + next(lines, "")
            if command is not None:
                yield command, "\n".join(expected)
            command, expected = line[2:], []
        elif command is not None:
            expected.append(line)
    if command is not None:
        yield command, "\n".join(expected)


class TutorialItem(pytest.Item):
    def runtest(self):
        from hsv_jsbsim.cli import main  # the package under test, imported once per session

        with tempfile.TemporaryDirectory(prefix=f"tutorial_{self.name}_") as scratch:
            self.run_page(main, Path(scratch))

    def run_page(self, main, scratch: Path):
        for name in LINKED:
            if (ROOT / name).exists():
                (scratch / name).symlink_to(ROOT / name)
        text = self.path.read_text(encoding="utf-8")
        globs: dict = {"__name__": f"tutorial_{self.name}"}
        parser, checker = doctest.DocTestParser(), doctest.OutputChecker()
        old_cwd = Path.cwd()
        os.chdir(scratch)
        try:
            for lang, body, options, lineno in blocks(text):
                if "caption" in options and lang != "pycon" and lang != "console":
                    # A file shown on the page (a study, a vehicle): written where it says.
                    (scratch / options["caption"]).write_text(body, encoding="utf-8")
                elif lang == "pycon":
                    test = parser.get_doctest(body, globs, self.name, str(self.path), lineno - 1)
                    out = io.StringIO()
                    runner = doctest.DocTestRunner(checker=checker, optionflags=FLAGS)
                    runner.run(test, out=out.write, clear_globs=False)
                    globs.update(test.globs)  # DocTest works on a copy: carry its names on
                    if runner.failures:
                        raise TutorialFailure(f"{self.path.name}, block at line {lineno}:\n{out.getvalue()}")
                elif lang == "python":
                    code = compile("\n" * (lineno - 1) + body, str(self.path), "exec")
                    exec(code, globs)  # the page's own code, as a reader runs it
                elif lang == "console":
                    for command, expected in console_commands(body):
                        argv = shlex.split(command)
                        if argv[0] != "hsv":
                            raise TutorialFailure(
                                f"{self.path.name}:{lineno}: only hsv commands run on a tutorial page, not {command!r}"
                            )
                        stdout, stderr = io.StringIO(), io.StringIO()
                        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                            try:
                                status = main(argv[1:])
                            except SystemExit as exc:  # argparse: a usage error or --help
                                status = exc.code if isinstance(exc.code, int) else 1
                        if status != 0:
                            raise TutorialFailure(
                                f"{self.path.name}:{lineno}: `{command}` exited {status}\n{stderr.getvalue()}"
                            )
                        want = expected.strip()
                        if want and not checker.check_output(want + "\n", stdout.getvalue(), FLAGS):
                            raise TutorialFailure(
                                f"{self.path.name}:{lineno}: `{command}` printed\n{stdout.getvalue()}\nexpected\n{want}"
                            )
        finally:
            os.chdir(old_cwd)

    def repr_failure(self, excinfo):
        if isinstance(excinfo.value, TutorialFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, 0, f"tutorial {self.name}"
