"""The fixed figure layouts (issue 17, :mod:`hsv_jsbsim.plots.layout`) leave no text clipped or
overlapping.

The figures of ``hsv reproduce`` and ``hsv lateral chart`` no longer use Matplotlib's
constrained layout (60 % of their time); their margins are set in inches.  Each figure is drawn
here as it is saved (Agg), and every visible text (titles, axis and colour-bar labels, tick
labels, legends, annotations, the suptitle) is checked against the figure's edges, against
every other text of another axes, and against the plotting area of every other axes (a colour
bar's label running into the next panel, a tick label under a neighbour's frame).  The inputs
are synthetic, with the longest labels the figures draw.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
import xarray as xr

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TOL_PX = 1.0
#: Least gap between two texts of different axes [pt] (a colour bar's label touching the next
#: panel's axis label reads as that panel's).
GAP_PT = 2.0


def _drawn_texts(fig):
    """``(text, owner)`` for every Text the figure draws, ``owner`` the axes it belongs to (None:
    the figure's own, the suptitle): each axes' drawn tick labels (those within its view limits:
    Matplotlib keeps the others as Text objects it does not draw), axis labels and offset
    texts, titles, annotations and legend.  (An axis label's ``.axes`` is not set, hence the
    explicit owner.)"""
    texts = [(t, None) for t in fig.texts]  # the suptitle among them
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        own = []
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.get_visible():
                continue
            for tick in axis._update_ticks():  # the ticks drawn (private, stable since 3.1)
                own += [lab for lab in (tick.label1, tick.label2) if lab.get_visible()]
            own += [axis.label, axis.offsetText]
        own += [ax.title, ax._left_title, ax._right_title, *ax.texts]
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            own += [*leg.get_texts(), leg.get_title()]
        texts += [(t, ax) for t in own]
    return texts


def _texts(fig, renderer):
    out = []
    for t, owner in _drawn_texts(fig):
        if not t.get_visible() or not t.get_text().strip():
            continue
        bb = t.get_window_extent(renderer)
        if not (np.isfinite([bb.x0, bb.y0, bb.x1, bb.y1]).all() and bb.width > 0 and bb.height > 0):
            continue
        out.append((t, owner, bb))
    return out


def _overlap(a, b, gap_px=-TOL_PX) -> bool:
    """Whether boxes ``a`` and ``b`` come closer than ``gap_px`` (negative: overlap by more)."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > -gap_px and min(a.y1, b.y1) - max(a.y0, b.y0) > -gap_px


def assert_laid_out(fig):
    """No text outside the figure, none over another axes' area, none within :data:`GAP_PT` of
    another axes' text."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    texts = _texts(fig, renderer)
    assert texts, "no text drawn"
    for t, _, bb in texts:
        assert bb.x0 >= -TOL_PX and bb.y0 >= -TOL_PX and bb.x1 <= W + TOL_PX and bb.y1 <= H + TOL_PX, (
            f"{t.get_text()!r} is clipped by the figure's edge: {bb} in {W:g} x {H:g} px"
        )
    axes = [ax for ax in fig.axes if ax.get_visible()]
    for t, owner, bb in texts:
        for ax in axes:
            if ax is owner:
                continue
            assert not _overlap(bb, ax.bbox), f"{t.get_text()!r} runs into the area of another axes ({ax.get_label()})"
    gap = GAP_PT / 72.0 * fig.dpi
    for (t1, o1, b1), (t2, o2, b2) in itertools.combinations(texts, 2):
        if o1 is o2 and o1 is not None:
            continue  # within one axes Matplotlib places its own texts
        assert not _overlap(b1, b2, gap), f"{t1.get_text()!r} overlaps or touches {t2.get_text()!r}"


def _lateral_maps():
    rng = np.random.default_rng(1)
    alt = np.linspace(20e3, 60e3, 9)
    scale = np.linspace(0.0, 20.0, 9)
    mach = np.linspace(5.0, 25.0, 7)
    freq = np.array([1.0, 10.0, 100.0])
    kf_as = -1.444 + rng.random((3, alt.size, scale.size))
    kp_as = np.clip(rng.normal(0.0, 0.1, (3, alt.size, scale.size)), 0.0, None)
    kp_as[1] = 0.0  # no tongue at 10 Hz (as for the real vehicle): a colour scale of +-1e-3
    kf_ma = -1.468 + rng.random((3, mach.size, alt.size))
    kp_ma = 9.886 * rng.random((3, mach.size, alt.size))
    eps = 1e-6
    return xr.Dataset(
        {
            "k_full_as": (("freq", "altitude", "scale"), kf_as),
            "k_paper_as": (("freq", "altitude", "scale"), kp_as),
            "k_full_ma": (("freq", "mach", "altitude"), kf_ma),
            "k_paper_ma": (("freq", "mach", "altitude"), kp_ma),
            "disagree_as": (("freq", "altitude", "scale"), ((kf_as > eps) != (kp_as > eps)).astype("int8")),
            "disagree_ma": (("freq", "mach", "altitude"), ((kf_ma > eps) != (kp_ma > eps)).astype("int8")),
        },
        coords={"freq": freq, "altitude": alt, "scale": scale, "mach": mach},
        attrs=dict(
            vehicle="htv2_like",
            mach_altitude_scale_map_mach=10.0,
            mach_altitude_map_scale=1.0,
            alpha_deg=0.0,
            k_neutral_log10_per_s=eps,
            roll_hold=1,
            yaw_damper=1,
            yaw_damper_kr_deg_per_deg_s=0.25,
            roll_hold_kphi_deg_per_deg=1.0,
            roll_hold_kp_deg_per_deg_s=0.1,
            lqr_schedule=1,
        ),
    )


@pytest.mark.parametrize("freq", [1.0, 10.0, 100.0])
def test_lateral_maps_figure(freq):
    from hsv_jsbsim.plots.lateral import maps_figure

    fig = maps_figure(_lateral_maps(), freq)
    try:
        assert fig.get_layout_engine() is None  # the fixed layout: drawn once
        assert_laid_out(fig)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("freqs", [[1.0], [1.0, 10.0, 100.0]])
def test_mathieu_stability_figure(freqs):
    from hsv_jsbsim.plots.mathieu import stability_figure

    fig, _ = stability_figure(freqs, n=16, points=[("20 km", 67.0, 2.5), ("50 km", 1.0, 0.01)])
    try:
        assert_laid_out(fig)
    finally:
        plt.close(fig)


def test_figure3():
    from hsv_jsbsim.plots.aero import figure3
    from hsv_jsbsim.report.analyses import figure3_data
    from hsv_jsbsim.report.paper import paper_numbers
    from hsv_jsbsim.vehicle.geometry import default_vehicle

    paper = paper_numbers()
    data = figure3_data(
        default_vehicle(),
        paper,
        surfaces=paper.figure3_surfaces,
        envelope_mach=np.arange(5.0, 25.1, 5.0),
        envelope_altitude_m=np.arange(10e3, 60.1e3, 10e3),
    )
    fig = figure3(data, "htv2_like")
    try:
        assert_laid_out(fig)
    finally:
        plt.close(fig)


class _Checked:
    """A ``save_figure`` stand-in that checks the figure, then saves it as the real one does."""

    def __init__(self, real):
        self.real, self.n = real, 0

    def __call__(self, fig, path, **kw):
        assert_laid_out(fig)
        self.n += 1
        return self.real(fig, path, **kw)


def test_jsbsim_beta_figure(tmp_path, monkeypatch):
    from hsv_jsbsim.report.stages import jsbsim as stage5

    check = _Checked(stage5.save_figure)
    monkeypatch.setattr(stage5, "save_figure", check)
    t = np.linspace(0.0, 6.0, 600)
    labels = [c[0] for c in stage5._jsbsim_cases(67.0, 2.5)]
    histories, rows = {}, []
    for i, label in enumerate(labels):
        for asm in ("paper", "full"):
            k = (0.2 * i - 0.8) if asm == "full" else 1e-3 * i
            beta = 10.0 ** (k * t) * np.abs(np.cos(2 * np.pi * t)) + 1e-14
            histories[(label, asm)] = pd.DataFrame({"time_s": t, "beta_deg": beta})
            rows.append(dict(case=label, assumptions=asm, k_jsbsim=k))
    stage5._beta_figure(histories, pd.DataFrame(rows), tmp_path / "beta.png")
    assert check.n == 1 and (tmp_path / "beta.png").stat().st_size > 0


@pytest.mark.parametrize("mechanism", [True, False])
@pytest.mark.parametrize("others", [[], ["prms_scale"]])
def test_montecarlo_k_map(tmp_path, monkeypatch, mechanism, others):
    from hsv_jsbsim.plots import montecarlo as mc

    check = _Checked(mc.save_figure)
    monkeypatch.setattr(mc, "save_figure", check)
    alt, mach = np.meshgrid([20e3, 27.5e3, 35e3], [6.0, 8.0, 10.0])
    ok = pd.DataFrame(
        {
            "altitude_m": alt.ravel(),
            "mach": mach.ravel(),
            "k_jsbsim": np.linspace(-0.8849, 0.9, alt.size),
            "k_mathieu": np.linspace(0.0, 1.191, alt.size),
        }
    )
    if mechanism:
        ok["mechanism"] = ["stable", "parametric_resonance", "static_divergence"] * 3
    mc._k_map(ok, "random", ["altitude_m", "mach", *others], tmp_path / "k_map.png", plt)
    assert check.n == 1


def test_montecarlo_scatter_and_histograms(tmp_path, monkeypatch):
    from hsv_jsbsim.plots import montecarlo as mc

    check = _Checked(mc.save_figure)
    monkeypatch.setattr(mc, "save_figure", check)
    n = 1200
    rng = np.random.default_rng(2)
    ok = pd.DataFrame(
        {
            "k_jsbsim": rng.normal(-0.5, 0.4, n),
            "k_mathieu": rng.normal(0.1, 0.3, n),
            "k_lateral": rng.normal(-0.5, 0.4, n),
            "max_abs_beta_deg": np.abs(rng.normal(0.0, 30.0, n)),
        }
    )
    mc._k_scatter(ok, tmp_path / "s.png", plt)
    mc._histograms(ok, tmp_path / "h.png", plt)
    assert check.n == 2


def test_a_histogram_of_equal_values_is_one_readable_bar(tmp_path, monkeypatch):
    """Every run's max |beta| is its initial 1 deg (the report's stage 6): one bar over a readable
    axis and the value written on the panel, not 1e-12-wide bins with an "1e-12+1" offset label."""
    from hsv_jsbsim.plots import montecarlo as mc

    v = 1.0 + 1e-13 * np.arange(12)
    fig, ax = plt.subplots()
    try:
        mc._hist_panel(ax, v, "max |beta| [deg]")
        fig.canvas.draw()
        assert ax.xaxis.get_offset_text().get_text() == ""
        lo, hi = ax.get_xlim()
        assert hi - lo > 0.1 and lo < 1.0 < hi
        assert any(t.get_text() == "all 12 runs: 1" for t in ax.texts)
        assert sum(p.get_height() for p in ax.patches) == 12
    finally:
        plt.close(fig)
    check = _Checked(mc.save_figure)
    monkeypatch.setattr(mc, "save_figure", check)
    ok = pd.DataFrame({"k_jsbsim": np.linspace(-1.0, -0.8, 12), "max_abs_beta_deg": v})
    mc._histograms(ok, tmp_path / "h.png", plt)
    assert check.n == 1


def test_the_check_finds_an_overlap():
    """The check itself: a colour bar squeezed against the next panel fails it."""
    from hsv_jsbsim.plots.layout import colorbar_beside, panel_grid

    fig, axes = panel_grid(1, 2, (6, 3), left=0.5, right=0.2, bottom=0.4, top=0.3, wspace=0.2)
    try:
        mesh = axes[0].pcolormesh(np.arange(12.0).reshape(3, 4))
        colorbar_beside(fig, mesh, axes[0], label="a long colour-bar label [unit]")
        axes[1].set_ylabel("y label")
        with pytest.raises(AssertionError):
            assert_laid_out(fig)
    finally:
        plt.close(fig)
