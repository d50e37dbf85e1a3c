"""Fixed figure layouts: panel grids and colour bars placed from margins given in inches.

Matplotlib's constrained layout measures every tick label, title and colour bar of a figure
(twice) before it draws it; for this package's figures that was about 60 % of a figure's
time (``python -m cProfile -m hsv_jsbsim lateral chart``: ``do_constrained_layout``), and it
makes ``savefig`` draw the figure twice.  The figures here have known contents (fonts, label
lines, colour bars), so their margins are set once, in inches, by :func:`panel_grid`, and
their colour bars sit in the gaps beside their panels (:func:`colorbar_beside`): the same
look, drawn once.  Margins in inches keep their size whatever the figure's size.
"""

from __future__ import annotations

__all__ = ["panel_grid", "grid_margins", "set_margins", "colorbar_beside", "COLORBAR_POWER_LIMITS"]


def grid_margins(fig, *, left, right, bottom, top, wspace=0.0, hspace=0.0, ncols=1, nrows=1) -> dict:
    """The ``left``, ``right``, ``bottom``, ``top``, ``wspace``, ``hspace`` keywords of
    ``fig.subplots_adjust`` or ``fig.add_gridspec`` (figure fractions) from margins and gaps in
    inches: ``left``, ``right``, ``bottom``, ``top`` from the figure's edges to the grid of
    ``nrows`` x ``ncols`` panels; ``wspace`` / ``hspace`` between its columns / rows."""
    w_in, h_in = fig.get_size_inches()
    width = (w_in - left - right - (ncols - 1) * wspace) / ncols  # a panel's mean width [in]
    height = (h_in - bottom - top - (nrows - 1) * hspace) / nrows
    if width <= 0 or height <= 0:
        raise ValueError(f"margins leave no room for the panels of a {w_in:g} x {h_in:g} in figure")
    return dict(
        left=left / w_in,
        right=1.0 - right / w_in,
        bottom=bottom / h_in,
        top=1.0 - top / h_in,
        wspace=wspace / width,
        hspace=hspace / height,
    )


def set_margins(fig, **inches) -> None:
    """``fig.subplots_adjust(**grid_margins(fig, **inches))``."""
    fig.subplots_adjust(**grid_margins(fig, **inches))


def panel_grid(nrows, ncols, figsize, *, left, right, bottom, top, wspace=0.0, hspace=0.0, **subplots_kw):
    """``plt.subplots(nrows, ncols, figsize=figsize, **subplots_kw)`` without a layout engine,
    its grid placed by :func:`set_margins` (inches).  Returns ``(fig, axes)``."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, layout="none", **subplots_kw)
    set_margins(
        fig, left=left, right=right, bottom=bottom, top=top, wspace=wspace, hspace=hspace, ncols=ncols, nrows=nrows
    )
    return fig, axes


#: A colour bar's tick labels switch to a power-of-ten offset (``1e-3`` above the bar) outside
#: 10^-2 .. 10^4, so that no label is wider than about five characters and the bar's label
#: stays in the gap the fixed layout leaves for it (a panel of k near 0, e.g. a colour scale of
#: +-1e-3, labelled its ticks -0.00075 and pushed the bar's label into the next panel).
COLORBAR_POWER_LIMITS = (-2, 4)


def colorbar_beside(fig, mappable, ax, *, pad=0.15, aspect=20.0, **colorbar_kw):
    """A colour bar of ``mappable`` right of ``ax``, ``pad`` inches from it, as tall as it and
    1/``aspect`` as wide (Matplotlib's default shape), in the gap the layout left for it, with
    compact tick labels (:data:`COLORBAR_POWER_LIMITS`).  Returns the colour bar."""
    from matplotlib.ticker import ScalarFormatter

    w_in, h_in = fig.get_size_inches()
    pos = ax.get_position()
    height = pos.height * h_in
    cax = fig.add_axes((pos.x1 + pad / w_in, pos.y0, height / aspect / w_in, pos.height))
    cb = fig.colorbar(mappable, cax=cax, **colorbar_kw)
    if isinstance(cb.formatter, ScalarFormatter):
        cb.formatter.set_powerlimits(COLORBAR_POWER_LIMITS)
        cb.update_ticks()
    return cb
