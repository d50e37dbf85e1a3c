"""Property-based tests (hypothesis) of every input a user gives (issue 16, item 6): vehicle
TOML files, meshes, study files, export grids and the numbers of the ``hsv`` commands.

Whatever the input, ``hsv`` either does its work (exit status 0) or refuses it with one line
``hsv: error: ...`` (exit status 2): never a traceback (status 1), never a numpy
RuntimeWarning (overflow, invalid value), never a NaN or an infinity in what it prints or
writes, and never a partial file (a ``*.part`` temporary, or an output half there after a
refusal).  The commands run in-process (:func:`hsv_jsbsim.cli.main`): the same code path as the
``hsv`` executable without the interpreter's start-up per case.  Each target's number of cases is
``max_examples`` below (``pytest --hypothesis-show-statistics`` prints the cases run).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from hsv_jsbsim import cli


def fuzz(max_examples: int):
    """The settings of every target: ``max_examples`` cases, no deadline (some cases build a
    database or fly JSBSim), the failing case printed for ``@reproduce_failure``."""
    return settings(
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
        print_blob=True,
    )


#: a NaN or an infinity as a number in printed or written text
_NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)


@pytest.fixture(autouse=True, scope="module")
def _memory_cap():
    """A case that tries to allocate without bound fails with MemoryError (a traceback, so the
    test fails) instead of taking the machine down: the address space is capped at what the test
    process uses now plus 4 GiB, for this module's tests only (Linux)."""
    try:
        import resource

        size_kib = next(
            int(x.split()[1]) for x in Path("/proc/self/status").read_text().splitlines() if x.startswith("VmSize")
        )
    except (ImportError, OSError, StopIteration):
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = size_kib * 1024 + 4 * 2**30
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``hsv argv`` in-process: (exit status, stdout, stderr); fails on a RuntimeWarning."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = cli.main([str(a) for a in argv])
            except SystemExit as exc:  # argparse's own usage error (e.g. "-inf" read as an option)
                status = exc.code
    runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not runtime, f"hsv {' '.join(map(str, argv))}: {runtime[0].category.__name__}: {runtime[0].message}"
    return status, out.getvalue(), err.getvalue()


def check_outcome(argv, status, out, err, *, output_text=True):
    """0 with finite output, or 2 with exactly one error line; never a traceback."""
    cmd = "hsv " + " ".join(map(str, argv))
    with contextlib.suppress(Exception):  # (outside a hypothesis test there is nothing to record)
        event(f"hsv {argv[0]} exit {status}")  # the share of accepted and refused cases, in the statistics
    assert "Traceback" not in err, f"{cmd}: traceback\n{err}"
    assert status in (0, 2), f"{cmd}: exit status {status}\n{err}"
    if status == 2 and err.startswith("usage: "):  # argparse: its usage, then "hsv ...: error: ..."
        assert re.match(r"hsv[\w -]*: error: ", err.strip().splitlines()[-1]), f"{cmd}: {err}"
    elif status == 2:
        lines = [ln for ln in err.splitlines() if ln.startswith("hsv: error: ")]
        assert len(lines) == 1, f"{cmd}: expected one error line, got\n{err}"
        # beside it only lines of hsv's own (warnings, progress such as "hsv mathieu chart: 50% ...")
        assert not any(ln.strip() and not ln.startswith("hsv") for ln in err.splitlines()), f"{cmd}: {err}"
    elif output_text:
        bad = _NONFINITE.search(out)
        assert bad is None, f"{cmd}: non-finite number {bad.group(0)!r} in the output\n{out}"


def no_partial_files(folder: Path):
    left = [p for p in Path(folder).rglob("*") if p.name.endswith((".part", ".tmp"))]
    assert not left, f"temporary files left: {left}"


# ------------------------------------------------------------------------------------------
# numbers: the edges of every range, the absurd, the non-finite, and ordinary values

EDGES = [0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 1e-9, 1e300, -1e300, 1e6, -1e6, 1e12]
EDGES += [1.0000001, 30.0, 30.000001, 86000.0, 86000.1, 89.99, 90.0, 0.1, 0.1000001, 5.0, 25.0]


@st.composite
def numbers(draw, lo=-1e3, hi=1e3, edges=EDGES, nonfinite=True, one_in=5):
    """An ordinary value in [lo, hi], or in about one case of ``one_in`` an edge value or (with
    ``nonfinite``) a NaN or an infinity."""
    if not rare(draw, one_in):
        return draw(st.floats(min_value=lo, max_value=hi, allow_nan=False))
    return draw(st.sampled_from(list(edges) + ([math.nan, math.inf, -math.inf] if nonfinite else [])))


def rare(draw, one_in: int = 4) -> bool:
    """True in about one case of ``one_in`` (hypothesis favours the simplest choice, so the
    ordinary branch must be the simple one)."""
    return draw(st.integers(0, 1000)) % one_in == 1  # (the ends 0 and 1000, which hypothesis likes, are not rare)


def opt(name, value) -> str:
    """``--name=value`` (the ``=`` keeps a leading minus from reading as an option)."""
    return f"--{name}={value!r}" if isinstance(value, float) else f"--{name}={value}"


# ------------------------------------------------------------------------------------------
# CLI numbers


@fuzz(150)
@given(
    a=numbers(-1e4, 1e4, [*EDGES, 9.8e7, -9.8e7, 1e8]),
    b=numbers(-1e4, 1e4, [*EDGES, 1.9e8, 2.1e8]),
    freq=numbers(1e-3, 1e3, [*EDGES, 1e-3, 1e-4, 1e9]),
    damping=numbers(-100, 100, [*EDGES, 2e4]),
    method=st.sampled_from(["floquet", "magnus"]),
)
@pytest.mark.slow
def test_fuzz_mathieu_k(a, b, freq, damping, method):
    argv = ["mathieu", "k", opt("a", a), opt("b", b), opt("freq", freq), opt("damping", damping), "--method", method]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)
    if status == 0:
        assert math.isfinite(float(out.splitlines()[-1]))


@fuzz(30)
@given(
    a=numbers(-200, 200, [0.0, 1e300, -1e300, 1e5]),
    b=numbers(-200, 200, [0.0, 1e300]),
    freq=numbers(0.2, 20, [0.0, -1.0, 1e-300]),
    periods=st.one_of(st.integers(1, 20), st.sampled_from([0, -3, 10**9])),
)
def test_fuzz_mathieu_k_paper_method(a, b, freq, periods):
    argv = ["mathieu", "k", opt("a", a), opt("b", b), opt("freq", freq), "--method", "paper", f"--periods={periods}"]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)


@fuzz(80)
@given(
    mach=numbers(1.0, 30.0),
    altitude=numbers(0.0, 86000.0),
    alpha=numbers(-90.0, 90.0),
    beta=numbers(-90.0, 90.0),
    rudder=st.one_of(st.none(), numbers(-30.0, 30.0)),
)
@pytest.mark.slow
def test_fuzz_aero_table(mach, altitude, alpha, beta, rudder):
    argv = ["aero", "table", "--csv", opt("mach", mach), opt("altitude", altitude), opt("alpha", alpha)]
    argv += [opt("beta", beta)] + ([] if rudder is None else [opt("rudder", rudder)])
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)
    if status == 0:
        rows = [line.split(",") for line in out.strip().splitlines()[1:]]
        assert rows and all(math.isfinite(float(x)) for row in rows for x in row)


@fuzz(40)
@given(
    mach=numbers(1.0, 30.0),
    altitudes=st.lists(numbers(0.0, 86000.0), min_size=1, max_size=3),
    alpha=numbers(-90.0, 90.0),
)
@pytest.mark.slow
def test_fuzz_aero_mathieu(mach, altitudes, alpha):
    argv = [
        "aero",
        "mathieu",
        opt("mach", mach),
        "--altitude=" + ",".join(repr(h) for h in altitudes),
        opt("alpha", alpha),
    ]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)


@fuzz(40)
@given(
    mach=numbers(1.0, 30.0),
    altitude=numbers(0.0, 86000.0),
    alpha=numbers(-90.0, 90.0),
    walls=st.lists(numbers(1.0, 5000.0, [0.0, -1.0, 1e300]), max_size=2),
)
@pytest.mark.slow
def test_fuzz_prms_spl(mach, altitude, alpha, walls):
    argv = ["prms", "spl", opt("mach", mach), opt("altitude", altitude), opt("alpha", alpha)]
    if walls:
        argv += ["--wall-temperature", *[repr(w) for w in walls]]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)


@fuzz(15)
@given(
    mach=numbers(5.0, 25.0),
    altitude=numbers(20000.0, 60000.0),
    freq=numbers(0.1, 100.0, [1e-9, 1e9, 0.0]),
    scale=numbers(0.0, 20.0, [1e300, -1e300, 1e5]),
    gain=st.one_of(st.none(), numbers(0.0, 1.0, [1e300, 1e6])),
)
def test_fuzz_lateral_k(mach, altitude, freq, scale, gain):
    argv = ["lateral", "k", opt("mach", mach), opt("altitude", altitude), opt("freq", freq), opt("scale", scale)]
    if gain is not None:
        argv.append(opt("yaw-damper-gain", gain))
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)


@fuzz(12)
@given(
    n=st.one_of(st.integers(8, 16), st.sampled_from([-1, 0, 7, 10**9])),
    freq=st.lists(numbers(0.5, 50.0, [0.0, -1.0, 1e-300, 1e300]), min_size=1, max_size=2),
    damping=numbers(0.0, 2.0, [1e300, -5.0]),
    orders=st.one_of(st.integers(0, 4), st.sampled_from([-1, 10**9])),
)
# found by the fuzzer: a subnormal damping made every k a subnormal decay, and the colour bar over
# that range could not be drawn (a matplotlib traceback)
@example(n=8, freq=[1.0], damping=2.225073858507203e-309, orders=0)
@pytest.mark.slow
def test_fuzz_mathieu_chart(n, freq, damping, orders):
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp) / "chart"
        argv = ["mathieu", "chart", "--quiet", "--out", out_dir, f"--n={n}", "--freq", *[repr(f) for f in freq]]
        argv += [opt("damping", damping), f"--orders={orders}"]
        status, out, err = run_cli(argv)
        check_outcome(argv, status, out, err, output_text=False)
        no_partial_files(tmp)
        if status == 2:
            assert not out_dir.exists(), "a refused chart left its output folder behind"
        else:
            import xarray as xr

            for nc in out_dir.glob("*.nc"):
                with xr.open_dataarray(nc) as k:
                    assert np.all(np.isfinite(k.values)), nc


@fuzz(25)
@given(
    mach=st.sampled_from(
        ["5:7:1", "2", "1.5,30", "10", "5:25:10"] * 2 + ["0.5:2:0.5", "29:31:1", "5:25:1e-7", "nan", "1e6"]
    ),
    alpha=st.sampled_from(["0", "-89:89:89", "-2,2"] * 2 + ["-90,0", "0:1:0", "5:1:1", "x", "0:1e-12:1e-15"]),
    beta=st.sampled_from(["0", "-5:5:5", "89.9"] * 2 + ["1e300", "-inf"]),
    altitude=st.sampled_from(["20000", "0", "86000"] * 2 + ["-1", "1e9", "nan", "1,2"]),
    ratio=numbers(0.1, 10.0, [0.0, -1.0, 1e300]),
)
@pytest.mark.slow
def test_fuzz_aero_build(mach, alpha, beta, altitude, ratio):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "aero.nc"
        argv = ["aero", "build", "--quiet", "--out", path, f"--mach={mach}", f"--alpha={alpha}", f"--beta={beta}"]
        argv += [f"--altitude={altitude}", opt("wall-temperature-ratio", ratio)]
        status, out, err = run_cli(argv)
        check_outcome(argv, status, out, err)
        no_partial_files(tmp)
        if status == 2:
            assert not path.exists()
        else:
            _assert_netcdf_finite(path)


def _assert_netcdf_finite(path):
    import xarray as xr

    with xr.open_dataset(path) as ds:
        for name, var in ds.variables.items():
            if var.dtype.kind == "f":
                assert np.all(np.isfinite(var.values)), f"{path}: {name} holds a NaN or inf"


# ------------------------------------------------------------------------------------------
# export grids


@st.composite
def axes(draw, lo, hi, edges):
    """A grid axis: mostly 1-3 increasing values, sometimes empty, unsorted or with an edge."""
    values = draw(st.lists(numbers(lo, hi, edges), min_size=1, max_size=3, unique=True))
    if not rare(draw):
        values = sorted(v for v in values if not math.isnan(v)) or [lo]
    return [] if rare(draw, 10) else values


GRID_AXIS = axes(-30.0, 30.0, [0.0, 89.9, 90.0, -90.0, 1e300])
MACH_AXIS = axes(1.5, 30.0, EDGES)


def _toml_list(values) -> str:
    def one(v):
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return repr(v)

    return "[" + ", ".join(one(v) for v in values) + "]"


@st.composite
def grid_texts(draw):
    lines = []
    for key, axis in (("mach", MACH_AXIS), ("alpha_deg", GRID_AXIS), ("beta_deg", GRID_AXIS)):
        if not rare(draw, 8):
            lines.append(f"{key} = {_toml_list(draw(axis))}")
        elif rare(draw, 2):
            lines.append(f'{key} = "{draw(st.sampled_from(["x", "1", ""]))}"')
    if draw(st.booleans()):
        h = draw(numbers(0.0, 86000.0))
        lines.append(f"altitude_m = {_toml_list([h])[1:-1] or '0.0'}")
    if draw(st.booleans()):
        lines.append("[deflections_deg]")
        ch = draw(st.sampled_from(["rudder", "elevator", "aileron", "flap"]))
        lines.append(f"{ch} = {_toml_list(draw(GRID_AXIS))}")
    if draw(st.integers(0, 9)) == 9:
        lines.insert(0, draw(st.sampled_from(["unknown_key = 1", "mach = [", "= 3"])))
    return "\n".join(lines) + "\n"


@fuzz(60)
@given(text=grid_texts(), fmt=st.sampled_from(["csv", "netcdf", "jsbsim", "daveml", "mat"]))
@pytest.mark.slow
def test_fuzz_export_grid(text, fmt):
    with tempfile.TemporaryDirectory() as tmp:
        grid = Path(tmp) / "grid.toml"
        grid.write_text(text)
        out = Path(tmp) / f"aero.{ {'netcdf': 'nc', 'daveml': 'dml', 'jsbsim': 'xml'}.get(fmt, fmt) }"
        argv = ["export", "--format", fmt, "--grid", grid, "--out", out]
        status, stdout, err = run_cli(argv)
        check_outcome(argv, status, stdout, err)
        no_partial_files(tmp)
        if status == 2:
            assert not out.exists()
            return
        if fmt == "netcdf":
            _assert_netcdf_finite(out)
        elif fmt == "mat":
            from scipy.io import loadmat

            for k, v in loadmat(out).items():
                if isinstance(v, np.ndarray) and v.dtype.kind == "f":
                    assert np.all(np.isfinite(v)), k
        else:
            bad = _NONFINITE.search(out.read_text())
            assert bad is None, f"{fmt}: {bad.group(0)!r} in {out.name}"


# ------------------------------------------------------------------------------------------
# vehicle TOML files and meshes

COORD = numbers(-5.0, 5.0, [0.0, 1e-12, 1e12, 1e300, -1e300], nonfinite=True)


def _toml_float(v) -> str:
    return _toml_list([v])[1:-1]


@st.composite
def vehicle_texts(draw):
    base = [(0.0, 0.0, 0.0), (-3.7, -0.4, 0.2), (-3.7, 0.4, 0.2), (-3.7, 0.0, -0.5)]
    verts = [list(v) for v in base]
    if draw(st.booleans()):  # half the bodies keep their shape, the others get one coordinate changed
        verts[draw(st.integers(0, 3))][draw(st.integers(0, 2))] = draw(COORD)
    scale = draw(st.sampled_from([1e-6, 1e6, -1.0])) if rare(draw) else 1.0
    verts = [tuple(c * scale for c in v) for v in verts]
    rings = [["A", "C", "B"], ["A", "B", "D"], ["A", "D", "C"], ["B", "C", "D"]]
    if draw(st.integers(0, 3)) == 3:
        rings = [r[::-1] if draw(st.booleans()) else r for r in rings]
    if draw(st.integers(0, 4)) == 4:
        rings = rings[: draw(st.integers(1, 3))]  # an open body
    names = "ABCD"
    lines = [
        'name = "fuzz"',
        f"density_kg_m3 = {_toml_float(draw(numbers(1.0, 1e4, [0.0, -1.0, 1e300])) if rare(draw) else 2000.0)}",
        "[reference]",
    ]
    for key in ("s_ref_m2", "b_ref_m", "c_ref_m"):
        v = draw(numbers(0.1, 10.0, [0.0, -1.0, 1e300, 1e-300])) if draw(st.integers(0, 7)) == 7 else 1.0
        lines.append(f"{key} = {_toml_float(v)}")
    vtext = ", ".join(f"{n} = [{', '.join(_toml_float(c) for c in v)}]" for n, v in zip(names, verts, strict=True))
    lines += ["[body]", f"vertices_m = {{ {vtext} }}", "[body.surfaces]"]
    lines += [f"S{i} = [{', '.join(repr(x) for x in r)}]" for i, r in enumerate(rings)]
    if draw(st.booleans()):
        lines += [
            "[[control_surface]]",
            'name = "fin"',
            'shape = "fin"',
            f"root_leading_edge_m = [-3.3, {_toml_float(draw(numbers(-1.0, 1.0)))}, 0.21]",
            f"root_chord_m = {_toml_float(draw(numbers(0.01, 1.0, [0.0, -0.5, 1e300])))}",
            f"tip_chord_m = {_toml_float(draw(numbers(0.0, 1.0, [-0.5])))}",
            f"span_m = {_toml_float(draw(numbers(0.01, 1.0, [0.0, 1e300])))}",
            f"le_sweep_deg = {_toml_float(draw(numbers(-80.0, 80.0, [90.0, -90.0])))}",
            f"cant_deg = {_toml_float(draw(numbers(-90.0, 90.0)))}",
            f"hinge_chord_fraction = {_toml_float(draw(numbers(0.0, 1.0, [-0.1, 1.1])))}",
            f"deflection_limits_deg = [{_toml_float(draw(numbers(-40.0, 0.0)))}, 25.0]",
            f"channels = {{ {draw(st.sampled_from(['rudder', 'elevator', 'flap']))} = 1.0 }}",
        ]
    if draw(st.integers(0, 9)) == 9:
        lines.insert(1, draw(st.sampled_from(["colour = 'red'", "density_kg_m3 = 'heavy'", "[reference"])))
    return "\n".join(lines) + "\n"


def test_a_fin_of_absurd_size_is_refused_in_one_line(tmp_path):
    """Found by the fuzzer: a fin spanning 1e300 m overflowed in the plate's area check (an
    OverflowError traceback); its vertices now meet the body's coordinate bound first."""
    from hsv_jsbsim.vehicle.geometry import MAX_COORDINATE_M

    text = (Path(__file__).resolve().parents[1] / "data" / "vehicles" / "htv2_like.toml").read_text()
    assert "span_m = 0.36312" in text
    path = tmp_path / "huge_fin.toml"
    path.write_text(text.replace("span_m = 0.36312", "span_m = 1e300", 1))
    argv = ["geometry", "--vehicle", path, "--json"]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)
    assert status == 2 and f"beyond the limit {MAX_COORDINATE_M:g} m" in err, err


def _vehicle_commands(path: Path):
    """geometry (JSON) and the aero table of a vehicle file: both 0 with finite numbers, or 2."""
    argv = ["geometry", "--vehicle", path, "--json"]
    status, out, err = run_cli(argv)
    check_outcome(argv, status, out, err)
    if status == 0:
        json.loads(out)
        argv = ["aero", "table", "--vehicle", path, "--csv", "--beta=-2,0,2"]
        status, out, err = run_cli(argv)
        check_outcome(argv, status, out, err)
    return status


@fuzz(80)
@given(text=vehicle_texts())
@pytest.mark.slow
def test_fuzz_vehicle_toml(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.toml"
        path.write_text(text)
        _vehicle_commands(path)


@st.composite
def mesh_texts(draw):
    """An OBJ file: a box or a tetrahedron, perturbed, scaled, opened, flipped or degenerate."""
    if draw(st.booleans()):
        verts = [(0, 0, 0), (-3, -0.5, 0.3), (-3, 0.5, 0.3), (-3, 0, -0.5)]
        faces = [(1, 3, 2), (1, 2, 4), (1, 4, 3), (2, 3, 4)]
    else:
        verts = [(x, y, z) for x in (0, -2) for y in (-0.5, 0.5) for z in (-0.3, 0.3)]
        faces = [(4, 2, 1), (3, 4, 1), (8, 7, 5), (6, 8, 5), (6, 5, 1), (2, 6, 1)]
        faces += [(8, 4, 3), (7, 8, 3), (7, 3, 1), (5, 7, 1), (8, 6, 2), (4, 8, 2)]
    scale = draw(st.sampled_from([1e-9, 1e9, 1e300])) if rare(draw) else 1.0
    verts = [[float(c) * scale for c in v] for v in verts]
    if draw(st.booleans()):
        verts[draw(st.integers(0, len(verts) - 1))][draw(st.integers(0, 2))] += draw(COORD)
    if draw(st.integers(0, 3)) == 3:
        faces = [f[::-1] if draw(st.booleans()) else f for f in faces]
    if draw(st.integers(0, 5)) == 5:
        faces = faces[: draw(st.integers(0, len(faces) - 1))]
    if draw(st.integers(0, 7)) == 7:
        faces = [*faces, faces[0]] if faces else [(1, 1, 1)]
    lines = [f"v {' '.join(repr(c) for c in v)}" for v in verts] + [f"f {a} {b} {c}" for a, b, c in faces]
    if draw(st.integers(0, 9)) == 9:
        lines.append(draw(st.sampled_from(["f 1 2 99", "v 1 2", "garbage"])))
    return "\n".join(lines) + "\n"


@fuzz(80)
@given(text=mesh_texts())
@pytest.mark.slow
def test_fuzz_mesh(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "body.obj"
        path.write_text(text)
        _vehicle_commands(path)


# ------------------------------------------------------------------------------------------
# study files

INPUT_VALUES = {  # ordinary values inside the aircraft's envelope (hsv_jsbsim.batch.envelope)
    "altitude_m": numbers(20000.0, 40000.0, [-1.0, 0.0, 86000.0, 86000.1, 1e300]),
    "mach": numbers(5.0, 25.0, [1.0, 4.99, 25.01, 30.0, 1e6]),
    "alpha_deg": numbers(-5.0, 15.0, [-90.0, 90.0, 1e300]),
    "cg_offset_m": numbers(-0.1, 0.1, [1e300, -5.0]),
    "prms_scale": numbers(0.0, 10.0, [-1.0, 1e300]),
    "freq_hz": numbers(0.5, 20.0, [0.0, -1.0, 1e-300, 1e300]),
    "beta0_deg": numbers(-5.0, 5.0, [0.0, 90.0, -1e300]),
}


@st.composite
def dispersions(draw, key):
    value = INPUT_VALUES[key]
    kinds = ["fixed", "list", "range", "uniform", "truncnorm"]
    kind = draw(st.sampled_from(["normal", "sobol"] if rare(draw, 8) else kinds))
    if kind == "sobol":
        return '{ dist = "sobol", low = 0.0 }'

    if kind == "fixed":
        return _toml_float(draw(value))
    if kind == "list":
        return _toml_list(draw(st.lists(value, min_size=0, max_size=3)))
    if kind == "range":
        last = f"num = {draw(st.integers(-1, 4))}" if draw(st.booleans()) else f"step = {_toml_float(draw(value))}"
        return f"{{ start = {_toml_float(draw(value))}, stop = {_toml_float(draw(value))}, {last} }}"
    if kind == "uniform":
        return f'{{ dist = "uniform", low = {_toml_float(draw(value))}, high = {_toml_float(draw(value))} }}'
    if kind == "normal":
        return f'{{ dist = "normal", mean = {_toml_float(draw(value))}, std = {_toml_float(draw(value))} }}'
    lo, hi = draw(value), draw(value)
    return (
        f'{{ dist = "truncnorm", mean = {_toml_float(draw(value))}, std = {_toml_float(draw(numbers(0.0, 10.0)))}, '
        f"low = {_toml_float(lo)}, high = {_toml_float(hi)} }}"
    )


@st.composite
def study_texts(draw):
    plan = draw(st.sampled_from(["grid", "lhs", "random"])) if not rare(draw, 10) else "sobol"
    lines = [
        "[study]",
        'name = "fuzz"',
        f'plan = "{plan}"',
        f"seed = {draw(st.sampled_from([-1, 2**64])) if rare(draw, 10) else draw(st.integers(0, 2**63 - 1))}",
    ]
    if plan != "grid" or draw(st.booleans()):
        lines.append(f"runs = {draw(st.sampled_from([0, -1, 10**12])) if rare(draw, 10) else draw(st.integers(1, 50))}")
    lines += [
        "[simulation]",
        f"duration_s = {_toml_float(draw(numbers(6.0, 60.0, [0.0, -1.0, 0.5, 1e300])))}",
        f"dt_s = {_toml_float(draw(numbers(1e-4, 2e-3, [0.0, 0.01, 1.0, 1e-300])))}",
    ]
    keys = draw(st.lists(st.sampled_from(sorted(INPUT_VALUES)), unique=True, max_size=4))
    split = draw(st.integers(0, len(keys)))
    lines.append("[nominal]")
    lines += [f"{k} = {_toml_float(draw(INPUT_VALUES[k]))}" for k in keys[:split]]
    lines.append(
        f'fluctuation = "{draw(st.sampled_from(["sine", "none", "broadband"])) if not rare(draw, 10) else "chaos"}"'
    )
    lines.append("[dispersions]")
    lines += [f"{k} = {draw(dispersions(k))}" for k in keys[split:]]
    if draw(st.integers(0, 9)) == 9:
        lines.insert(1, draw(st.sampled_from(["colour = 1", "[outputs]\nsave_histories = 3"])))
    return "\n".join(lines) + "\n"


@fuzz(150)
@given(text=study_texts())
@pytest.mark.slow
def test_fuzz_study_toml(text):
    from hsv_jsbsim.batch.study import load_study
    from hsv_jsbsim.errors import InputError

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(text)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                study = load_study(path)
                specs = study.specs() if study.n_runs <= 200 else [study.spec(0), study.spec(study.n_runs - 1)]
            except InputError:
                study = None
        assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], caught
        if study is None:  # refused: hsv mc run says so in one line, before Dask, leaving nothing
            out = Path(tmp) / "results"
            argv = ["mc", "run", path, "--out", out, "--no-progress"]
            status, stdout, err = run_cli(argv)
            check_outcome(argv, status, stdout, err)
            assert status == 2 and not out.exists()
            return
        for spec in specs:
            for key, value in spec.items():
                if isinstance(value, float):
                    assert math.isfinite(value), f"run {spec.get('run_id')}: {key} = {value!r}"


# ------------------------------------------------------------------------------------------
# JSBSim runs (a few: each is a real simulation)


@pytest.mark.slow
@fuzz(12)
@given(
    mach=numbers(5.0, 25.0, [1e6, 4.0, 26.0]),
    altitude=numbers(20000.0, 50000.0, [-1.0, 1e9]),
    beta0=numbers(-5.0, 5.0, [89.0, 90.0]),
    duration=numbers(0.05, 0.5, [0.0, 1e9, 1e-9]),
    dt=st.sampled_from([0.001, 0.002, 0.0, 0.2, 1e-9, math.nan]),
    fluctuation=st.sampled_from(["none", "sine", "broadband"]),
    freq=numbers(0.5, 20.0, [0.0, 1e9]),
)
def test_fuzz_simulate(mach, altitude, beta0, duration, dt, fluctuation, freq):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.csv"
        argv = ["simulate", opt("mach", mach), opt("altitude", altitude), opt("beta0", beta0)]
        argv += [opt("duration", duration), opt("dt", dt), "--fluctuation", fluctuation, "--out", path]
        if fluctuation == "sine":
            argv.append(opt("freq", freq))
        status, out, err = run_cli(argv)
        check_outcome(argv, status, out, err, output_text=False)
        no_partial_files(tmp)
        if status == 2:
            assert not path.exists()
        else:
            import pandas as pd

            frame = pd.read_csv(path)
            numeric = frame.select_dtypes("number").to_numpy(float)
            assert np.all(np.isfinite(numeric)), "NaN or inf in the written history"


def test_one_limit_on_the_length_of_a_run(tmp_path):
    """``hsv simulate --duration`` and a study's ``duration_s`` share one limit
    (:mod:`hsv_jsbsim.jsbsim.limits`): a study of 1e9 s runs was accepted, each run then
    exhausted its worker's memory."""
    from hsv_jsbsim.batch.study import load_study
    from hsv_jsbsim.errors import InputError
    from hsv_jsbsim.jsbsim.limits import MAX_DURATION_S

    too_long = 2 * MAX_DURATION_S
    status, out, err = run_cli(["simulate", f"--duration={too_long!r}", "--out", tmp_path / "run.csv"])
    check_outcome(["simulate"], status, out, err)
    assert status == 2 and f"{MAX_DURATION_S:g} s" in err and not (tmp_path / "run.csv").exists()
    text = (Path(__file__).resolve().parents[1] / "data" / "studies" / "smoke.toml").read_text()
    with pytest.raises(InputError, match=f"{MAX_DURATION_S:g} s"):
        load_study(text.replace("duration_s = 10.0", f"duration_s = {too_long!r}"))
