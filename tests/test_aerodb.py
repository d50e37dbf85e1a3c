"""Tests of hsv_jsbsim.aero.database (the aero database) and the ``hsv aero`` commands.

References: the facet-flow evaluation itself at finer central-difference steps (for the stored
derivatives), NetCDF round trips, the paper's LaTeX source (for the transcribed tables) and each
bad input of the issue.
"""

from __future__ import annotations

import io
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from facetflow_fd import rate_central_difference
from hsv_jsbsim import cli
from hsv_jsbsim.aero import database as aerodb
from hsv_jsbsim.aero import facetflow as ff
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.prms import levels as fluctuation
from hsv_jsbsim.vehicle.geometry import default_vehicle

TEX = Path(__file__).resolve().parents[2] / "shared" / "seed" / "wei_huang_mathieu_hsv.tex"


@pytest.fixture(scope="module")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="module")
def ds(vehicle):
    return aerodb.build(
        vehicle,
        mach=[6.0, 10.0, 22.0],
        alpha_deg=[-4.0, 0.0, 8.0],
        beta_deg=[-3.0, 0.0, 2.0, 5.0],
        altitude_m=30000.0,
        rudder=[-10.0, 0.0, 15.0],
    )


def test_schema(ds, vehicle):
    assert tuple(ds["CX"].dims) == ("mach", "alpha", "beta", "rudder")
    for k in ("CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"):
        assert ds[k].dims == ("mach", "alpha", "beta", "rudder")
    for k in aerodb.STABILITY_DERIVATIVES:
        assert ds[k].attrs["units"] == "1/rad"
        assert ds[f"{k}_per_deg"].attrs["units"] == "1/deg"
        np.testing.assert_allclose(ds[f"{k}_per_deg"], ds[k] * np.pi / 180, rtol=1e-15)
    for k in aerodb.DAMPING_DERIVATIVES:
        assert ds[k].dims == ("mach", "alpha", "beta")
    assert ds["prms_over_qbar"].dims == ("mach", "alpha", "beta", "rudder", "facet")
    assert ds["cp"].dims == ds["prms_over_qbar"].dims
    assert ds["mach"].attrs["units"] == "1" and ds["alpha"].attrs["units"] == "deg"
    assert ds["beta"].attrs["units"] == "deg" and ds["rudder"].attrs["units"] == "deg"
    assert list(ds["facet_name"].values[:4]) == ["ABC", "ABD", "ACD", "BCD"]
    assert ds.sizes["facet"] == len(vehicle.facets) + 2 * len(vehicle.control_surfaces)
    for key in (
        "vehicle",
        "gamma",
        "method",
        "n_detached",
        "s_ref_m2",
        "b_ref_m",
        "c_ref_m",
        "cg_m",
        "altitude_m",
        "hsv_jsbsim_version",
    ):
        assert key in ds.attrs
    assert ds.attrs["vehicle"] == "htv2_like" and ds.attrs["altitude_m"] == 30000.0
    for name, var in ds.data_vars.items():
        assert not np.isnan(var.values).any(), name


def test_values_equal_the_facet_flow_and_derivatives_its_central_differences(ds, vehicle):
    sel = dict(mach=10.0, alpha=8.0, beta=2.0, rudder=15.0)
    m, a, b = 10.0, np.radians(8.0), np.radians(2.0)
    base = ff.evaluate(vehicle, m, a, b, channels_deg={"rudder": 15.0})
    for k in ("CX", "CY", "CZ", "Cl", "Cm", "Cn", "CL", "CD"):
        np.testing.assert_allclose(float(ds[k].sel(sel)), getattr(base, k), rtol=1e-13)
    h = 1e-5
    for name, (coef, angle) in aerodb.STABILITY_DERIVATIVES.items():
        da, db = (h, 0.0) if angle == "alpha" else (0.0, h)
        fd = (
            getattr(ff.evaluate(vehicle, m, a + da, b + db, channels_deg={"rudder": 15.0}), coef)
            - getattr(ff.evaluate(vehicle, m, a - da, b - db, channels_deg={"rudder": 15.0}), coef)
        ) / (2 * h)
        np.testing.assert_allclose(float(ds[name].sel(sel)), fd, rtol=1e-5, atol=1e-9)
    hr = 1e-5
    sel3 = dict(mach=10.0, alpha=8.0, beta=2.0)
    for name, (coef, j) in aerodb.DAMPING_DERIVATIVES.items():
        fd = rate_central_difference(vehicle, coef, j, hr, m, a, b)
        np.testing.assert_allclose(float(ds[name].sel(sel3)), fd, rtol=1e-5, atol=1e-8)


def _laganelli_behind_oblique_shock(mach, theta_rad, gamma=1.4):
    """p_rms / q_inf on a flat windward facet by an independent route: pygasflow's oblique-shock
    solver for the edge state, then Laganelli's correlation written out (Tw/Te = 1):
    p_rms / q_inf = 0.006 (rho_e / rho_inf) (V_e / V_inf)^2 / (1 + 0.13 M_e^2)."""
    import warnings

    from pygasflow.solvers import oblique_shockwave_solver

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = oblique_shockwave_solver("mu", mach, "theta", np.degrees(theta_rad), gamma=gamma)
    md, dr, tr = (float(np.asarray(out[k])) for k in (2, 7, 8))
    velocity_ratio = md * np.sqrt(tr) / mach
    return 0.006 * dr * velocity_ratio**2 / (1.0 + 0.13 * md * md)


@pytest.mark.slow
def test_prms_over_qbar_on_the_windward_face_matches_pygasflow_and_laganelli(ds, vehicle):
    """The lower surface ABC at alpha = 8 deg: the stored p_rms/qbar (database) and the
    p_rms of :func:`hsv_jsbsim.prms.levels.facet_prms` at two altitudes against the shock
    solved by pygasflow and the correlation written out here."""
    pytest.importorskip("pygasflow")
    n = ff.prepare(vehicle).normals[0]  # ABC, outward
    a, b = np.radians(8.0), 0.0
    u_hat = np.array([np.cos(a) * np.cos(b), np.sin(b), np.sin(a) * np.cos(b)])  # flight direction, body axes
    theta = np.arcsin(n @ u_hat)
    assert theta > 0  # windward
    assert str(ds["facet_name"].values[0]) == "ABC"
    for mach in (6.0, 10.0, 22.0):
        expected = _laganelli_behind_oblique_shock(mach, theta)
        stored = float(ds["prms_over_qbar"].sel(mach=mach, alpha=8.0, beta=0.0, rudder=0.0).values[0])
        assert stored == pytest.approx(expected, rel=1e-12), mach
    for alt in (10000.0, 45000.0):
        fp = fluctuation.facet_prms(vehicle, 10.0, alt, 8.0, 0.0)
        assert float(fp.prms_Pa[0] / fp.qbar_Pa) == pytest.approx(
            _laganelli_behind_oblique_shock(10.0, theta), rel=1e-12
        )


def test_netcdf_round_trip_is_exact(ds, tmp_path):
    path = aerodb.save(ds, tmp_path / "db.nc")
    back = aerodb.load(path)
    xr.testing.assert_identical(back, ds)
    for k in ds.data_vars:
        assert np.array_equal(back[k].values, ds[k].values)
    assert back.attrs["n_detached"] == ds.attrs["n_detached"]


def test_detached_facets_are_counted(vehicle):
    # at alpha 60 deg the lower surface is beyond detachment at Mach 5 (theta_max ~ 41 deg)
    d = aerodb.build(vehicle, [5.0], [60.0], [0.0])
    assert d.attrs["n_detached"] >= 1
    assert not np.isnan(d["CX"].values).any()


def test_no_deflection_dimension_and_progress(vehicle):
    calls = []
    d = aerodb.build(vehicle, np.arange(5.0, 9.0), [0.0, 2.0], [0.0], progress=lambda i, n: calls.append((i, n)))
    assert d["CX"].dims == ("mach", "alpha", "beta")
    assert calls[-1] == (4, 4)


def test_ensure_in_envelope(ds):
    aerodb.ensure_in_envelope(ds, mach=10.0, alpha_deg=[0.0, 8.0], beta_deg=-3.0, rudder=15.0)
    with pytest.raises(InputError, match="mach"):
        aerodb.ensure_in_envelope(ds, mach=25.0)
    with pytest.raises(InputError, match="alpha_deg"):
        aerodb.ensure_in_envelope(ds, alpha_deg=-5.0)
    with pytest.raises(InputError, match="elevator"):
        aerodb.ensure_in_envelope(ds, elevator=0.0)


def test_nan_in_a_coefficient_raises(vehicle, monkeypatch):
    real = ff.local_flow

    def broken(*args, **kw):
        out = real(*args, **kw)
        p = np.array(out.p_ratio, dtype=float)
        p.flat[0] = np.nan
        return ff.LocalFlow(out.regime, p, out.rho_ratio, out.T_ratio, out.mach, out.velocity_ratio)

    monkeypatch.setattr(ff, "local_flow", broken)
    with pytest.raises(RuntimeError, match="NaN"):
        aerodb.build(vehicle, [10.0], [0.0], [0.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mach=[1.0, 5.0]), "mach"),
        (dict(mach=[0.5]), "mach"),
        (dict(alpha_deg=[0.0, 90.0]), "alpha"),
        (dict(beta_deg=[-91.0, 0.0]), "beta"),
        (dict(alpha_deg=[np.nan]), "alpha"),
        (dict(mach=[np.inf]), "mach"),
        (dict(rudder=[0.0, 30.0]), "outside its range"),
        (dict(elevator=[-26.0]), "outside its range"),
        (dict(altitude_m=90000.0), "altitude"),
        (dict(altitude_m=-10.0), "altitude"),
        (dict(flap=[0.0]), "flap"),
        (dict(beta_deg=[2.0, 1.0]), "increasing"),
    ],
)
def test_bad_input(vehicle, kwargs, match):
    args = dict(mach=[10.0], alpha_deg=[0.0], beta_deg=[0.0])
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        aerodb.build(vehicle, **args)


def test_paper_tables_transcription_matches_the_tex():
    if not TEX.is_file():
        pytest.skip("paper source not available")
    tex = TEX.read_text()
    tab = aerodb.paper_tables()
    for number in (1, 2):
        body = tex[tex.index(f"\\label{{table{number}}}") :]
        body = body[: body.index("\\end{tabular}")]
        rows = []
        for line in body.splitlines():
            cells = [c.strip() for c in line.strip().rstrip("\\").split("&")]
            if len(cells) == 9 and re.fullmatch(r"-?\d+", cells[0]):
                rows.append([float(c) for c in cells])
        ours = tab[tab["table"] == number][["beta_deg", "Cx", "Cy", "Cz", "Cl", "Cm", "Cn", "L_Nm", "N_Nm"]].to_numpy()
        assert len(rows) == 11
        np.testing.assert_array_equal(ours, np.array(rows))


# ------------------------------------------------------------------------------------------
# command line


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def test_cli_table_csv(vehicle):
    code, out, _ = _run(
        ["aero", "table", "--mach", "10", "--altitude", "20000", "--alpha", "0", "--beta=-2:2:1", "--csv"]
    )
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[0] == "beta_deg,Cx,Cy,Cz,Cl,Cm,Cn,L_Nm,N_Nm"
    vals = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    np.testing.assert_array_equal(vals[:, 0], [-2, -1, 0, 1, 2])
    res = ff.evaluate(vehicle, 10.0, 0.0, np.radians(vals[:, 0]))
    np.testing.assert_allclose(vals[:, 6], res.Cn, rtol=1e-9, atol=1e-15)
    from hsv_jsbsim.aero.atmosphere import dynamic_pressure_Pa

    qsb = float(dynamic_pressure_Pa(20000.0, 10.0)) * vehicle.s_ref_m2 * vehicle.b_ref_m
    np.testing.assert_allclose(vals[:, 8], res.Cn * qsb, rtol=1e-9, atol=1e-9)


def test_cli_table_text_shows_the_paper_and_mathieu():
    code, out, _ = _run(["aero", "table", "--altitude", "50000", "--beta=-1:1:1"])
    assert code == 0
    assert "paper" in out and "7.1186" in out and "6.5142" in out  # Table 2's L, N at beta -/+1
    assert "a(1/s^2)" in out


def test_cli_build_and_bad_input(tmp_path):
    out_file = tmp_path / "db.nc"
    code, _out, err = _run(
        [
            "aero",
            "build",
            "--out",
            str(out_file),
            "--mach",
            "8:10:1",
            "--alpha",
            "0,4",
            "--beta=-2:2:2",
            "--rudder=-5,5",
        ]
    )
    assert code == 0 and out_file.is_file()
    assert "3/3" in err  # the progress bar reached the end
    d = aerodb.load(out_file)
    assert d["CX"].dims == ("mach", "alpha", "beta", "rudder")
    np.testing.assert_array_equal(d["mach"], [8.0, 9.0, 10.0])
    for argv, word in (
        (["aero", "table", "--mach", "1"], "mach"),
        (["aero", "table", "--beta", "95"], "beta"),
        (["aero", "table", "--altitude", "90000"], "altitude"),
        (["aero", "table", "--rudder", "40"], "range"),
        (["aero", "table", "--alpha", "x"], "--alpha"),
        (["aero", "build", "--out", str(tmp_path / "x.nc"), "--mach", "0.5:2:0.5"], "mach"),
    ):
        code, _, err = _run(argv)
        assert code == 2 and word in err, (argv, err)


def test_cli_build_refuses_a_missing_output_folder_before_building(tmp_path):
    code, out, err = _run(
        ["aero", "build", "--out", str(tmp_path / "nope" / "db.nc"), "--mach", "8:10:1", "--alpha", "0", "--beta", "0"]
    )
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [
        f"hsv: error: output folder {str(tmp_path / 'nope')!r} does not exist "
        f"(for {str(tmp_path / 'nope' / 'db.nc')!r})"
    ]  # no progress bar: not built


def test_save_refuses_a_missing_folder_and_leaves_no_partial_file(ds, tmp_path, monkeypatch):
    with pytest.raises(InputError, match="output folder"):
        aerodb.save(ds, tmp_path / "nope" / "db.nc")

    def half_written(self, path, **kwargs):
        Path(path).write_bytes(b"CDF partial")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_written)
    with pytest.raises(OSError, match="disk full"):
        aerodb.save(ds, tmp_path / "db.nc")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "text, message",
    [
        ("5:-5:1", "--beta range '5:-5:1' needs start <= stop and a positive step"),
        ("0:5:0", "--beta range '0:5:0' needs start <= stop and a positive step"),
        ("0:inf:1", "--beta range '0:inf:1' must be finite"),
        (",", "--beta needs at least one value, got ','"),
        ("a:b", "--beta must be a number, a list a,b,c or a range start:stop:step, got 'a:b'"),
    ],
)
def test_cli_range_errors_say_what_is_wrong(text, message):
    code, out, err = _run(["aero", "table", f"--beta={text}"])
    assert code == 2 and out == "" and err.strip() == f"hsv: error: {message}"


def test_cli_ranges_are_inclusive():
    from hsv_jsbsim.commands.aero import parse_range

    np.testing.assert_array_equal(parse_range("-5:5:2.5"), [-5.0, -2.5, 0.0, 2.5, 5.0])
    np.testing.assert_array_equal(parse_range("0:1:0.1"), np.arange(11) * 0.1)
    np.testing.assert_array_equal(parse_range("3, 1,2"), [3.0, 1.0, 2.0])
