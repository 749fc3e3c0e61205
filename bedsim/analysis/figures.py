"""The PNG figures of ``bedsim analyze``, drawn with matplotlib's Agg canvas.

Each function takes plain arrays (SI units; computed by
:mod:`bedsim.analysis`), writes one PNG and returns its path. Figures are
built on :class:`matplotlib.figure.Figure` with an Agg canvas, never through
``pyplot``, so that no display and no global figure state are involved.
Every axis carries its unit, every title the case name(s), every figure a
legend.

Figure numbers follow Schmeeckle & Nelson (2003): fig07 flux against time,
fig08 phi_s against tau* (Eq. 52, 53) with the laws of
:mod:`bedsim.transport_laws`, fig10 hiding against grain size, fig11 pocket
angle against grain size, fig12 hiding against pocket angle, fig13 mean
transport against the amplitude of a sinusoidal forcing.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from bedsim.analysis import transport_laws as laws

DPI = 120
_MARKERS = ("o", "s", "D", "^", "P", "X", "*", "h", "<", ">")
_TITLE_CHARS = 70
TAU = r"$\tau^*$"
PHI = r"$\phi_s$"
D_RATIO = r"grain size $D/D_{50}$ [-] ($D_{50}$ by volume)"
HIDING = r"hiding ratio $(U_r/U_0)^2$ [-], time mean"


def _figure(width=7.0, height=4.8):
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _save(fig, path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path


def _colour(i):
    return f"C{i % 10}"


def names_title(labels) -> str:
    """Case names for a title, shortened to about 70 characters."""
    labels = list(labels)
    text = ", ".join(labels)
    if len(text) <= _TITLE_CHARS:
        return text
    shown = []
    for label in labels:
        if len(", ".join(shown + [label])) > _TITLE_CHARS - 12:
            break
        shown.append(label)
    return ", ".join(shown) + f" and {len(labels) - len(shown)} more"


def _quartile_bars(ax, bins, bin_width, colour, label):
    """Binned medians at the bin centres, vertical bars from the lower to the
    upper quartile, horizontal bars spanning the bin (bins as
    :func:`bedsim.analysis.binned_quartiles` returns)."""
    centres, q25, median, q75, _counts = bins
    if len(centres) == 0:
        return
    ax.errorbar(centres, median, yerr=[median - q25, q75 - median], xerr=0.5 * bin_width,
                fmt="-o", color=colour,
                ecolor=colour, capsize=4, lw=1.5, ms=6, mec="k", mew=0.6, label=label)


# --------------------------------------------------------------------------


def flux_figure(path, label, edges, flux, time, u, lag) -> Path:
    """fig07: flux per bin [m2/s] (steps) and forcing velocity [m/s]
    (twin axis) against time [s]; the peak lag [s] in the title."""
    fig, ax = _figure(7.5, 5.0)
    if len(flux):
        ax.stairs(flux, edges, color="C0", lw=2, baseline=None,
                  label=r"net flux $q_s$ per bin (left axis)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"flux per unit width $q_s$ [m$^2$/s]", color="C0")
    twin = ax.twinx()
    twin.plot(time, u, color="C3", lw=1.2, marker=".",
              label="forcing velocity u at x = 0 (right axis)")
    twin.set_ylabel("forcing velocity u [m/s]", color="C3")
    lag_text = (f"peak lag of flux behind forcing: {lag:.3g} s" if np.isfinite(lag)
                else "peak lag undefined (flux or forcing constant)")
    ax.set_title(f"{label}: transport and forcing\n{lag_text}")
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    handles.append(Line2D([], [], ls="none", label=lag_text))
    # Below the axes: the flux and the forcing fill the whole plot area.
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize="small")
    return _save(fig, path)


def _log_limits(values):
    """Decade limits around the positive finite values."""
    pos = np.asarray([v for v in values if np.isfinite(v) and v > 0])
    if pos.size == 0:
        return 1e-5, 1.0
    return (10.0 ** (math.floor(math.log10(pos.min())) - 1),
            10.0 ** math.ceil(math.log10(pos.max() * 1.5)))


def phi_tau_figure(path, points, tau_c, mpm, title=None) -> Path:
    """fig08: phi_s against tau* on a log phi axis.

    ``points``: (label, tau* [1], phi_s_mean [1]) per run, or (label,
    tau*, phi_s, standard error of phi_s) per ensemble, drawn with
    error bars of one standard error; ``mpm``: the
    (tau*, phi) arrays of the flume runs. Runs with phi_s <= 0 (no net
    transport) cannot sit on a log axis: they are drawn as open downward
    triangles on the lower axis limit and say so in the legend. Runs with
    NaN phi_s (no flux bins) are left out.
    """
    mpm_tau, mpm_phi = mpm
    fig, ax = _figure(7.5, 5.5)
    taus = [p[1] for p in points if np.isfinite(p[1])]
    tau_max = max([0.3] + [1.15 * t for t in taus])
    grid = np.linspace(0.0, tau_max, 600)
    curves = (
        (laws.fernandez_luque_van_beek(grid, tau_c),
         rf"Fernandez-Luque & van Beek (1976): 5.7 ({TAU} - {tau_c:g})$^{{1.5}}$", "-"),
        (laws.meyer_peter_mueller(grid),
         rf"Meyer-Peter & Müller (1948): 8 ({TAU} - 0.047)$^{{1.5}}$", "--"),
        (laws.wong_parker(grid), rf"Wong & Parker (2006): 3.97 ({TAU} - 0.0495)$^{{1.5}}$", ":"),
    )
    lo, hi = _log_limits(list(mpm_phi) + [p[2] for p in points] + [c[0][-1] for c in curves])
    ax.scatter(mpm_tau, mpm_phi, s=14, color="0.6", alpha=0.8, zorder=1,
               label=f"Meyer-Peter & Müller (1948) flume runs (n = {len(mpm_tau)}, Recking 2010)")
    for phi, label, style in curves:
        ax.plot(grid, np.where(phi >= lo, phi, np.nan), "k", ls=style, lw=1.3, label=label,
                zorder=2)
    for i, (label, tau, phi, *se) in enumerate(points):
        if not (np.isfinite(tau) and np.isfinite(phi)):
            continue
        if phi > 0:
            err = se[0] if se and np.isfinite(se[0]) else None
            ax.errorbar(tau, phi, yerr=None if err is None else [[min(err, 0.999 * phi)], [err]],
                        ls="none", marker=_MARKERS[i % len(_MARKERS)], ms=9, color=_colour(i),
                        mec="k", capsize=3, zorder=3,
                        label=f"{label} (bedsim)" + ("" if err is None else ", ± 1 s.e."))
        else:
            ax.plot(tau, lo, ls="none", marker="v", ms=10, mfc="none", mew=2, color=_colour(i),
                    clip_on=False,
                    label=rf"{label} (bedsim): {PHI} $\leq$ 0, drawn on the lower limit",
                    zorder=3)
    ax.set_yscale("log")
    ax.set_ylim(lo, hi)
    ax.set_xlim(0.0, tau_max)
    ax.set_xlabel(f"Shields stress {TAU} [-] (Eq. 53)")
    ax.set_ylabel(f"dimensionless transport rate {PHI} [-] (Eq. 52)")
    ax.set_title("Transport rate against Shields stress"
                 + (f"\n{title}" if title else ": " + names_title(p[0] for p in points)))
    ax.legend(loc="lower right", fontsize="x-small", framealpha=0.9)
    return _save(fig, path)


def hiding_figure(path, series, bin_width, grains="free grains") -> Path:
    """fig10: per-grain hiding ratio against D/D50, one colour per run.

    ``series``: (label, D/D50, hiding, bins) per run, of the grains that
    ``grains`` names in the legend and title (``"topmost grains"``, as in
    the paper, or ``"free grains"``); ``bins`` as
    :func:`bedsim.analysis.binned_quartiles` returns. The legend gives each
    run's number of grains drawn (those with a finite hiding).
    """
    fig, ax = _figure()
    for i, (label, d_ratio, hiding, bins) in enumerate(series):
        c = _colour(i)
        n = int(np.count_nonzero(np.isfinite(d_ratio) & np.isfinite(hiding)))
        ax.scatter(d_ratio, hiding, s=12, color=c, alpha=0.45, lw=0,
                   label=f"{label}: {grains} (n = {n})")
        _quartile_bars(ax, bins, bin_width, c,
                       f"{label}: bin median, bars 25-75 % and bin ({bin_width:g} $D_{{50}}$)")
    ax.set_xlabel(D_RATIO)
    ax.set_ylabel(HIDING)
    ax.set_title(f"Hiding against grain size, {grains}: {names_title(s[0] for s in series)}")
    ax.legend(fontsize="small", framealpha=0.85)
    return _save(fig, path)


def pocket_figure(path, series, bin_width) -> Path:
    """fig11: pocket angle [degree] against D/D50, before and after in two
    colours, and beside it the distribution of the angles (fraction of the
    grains per 5 degrees); ``series``: (label, D/D50, angle, median angle,
    bins)."""
    fig = Figure(figsize=(9.0, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax, side = fig.subplots(1, 2, sharey=True, width_ratios=(3, 1))
    colours = ("C0", "C3")
    edges = np.arange(0.0, 95.0, 5.0)
    for i, (label, d_ratio, angle, median, bins) in enumerate(series):
        c = colours[i % 2]
        ok = np.isfinite(angle)
        n = int(np.count_nonzero(ok))
        ax.scatter(d_ratio, angle, s=12, color=c, alpha=0.45, lw=0,
                   label=f"{label}: grains at the top (n = {n}), median {median:.1f}°")
        _quartile_bars(ax, bins, bin_width, c,
                       f"{label}: bin median, bars 25-75 % and bin ({bin_width:g} $D_{{50}}$)")
        if n:
            side.hist(angle[ok], bins=edges, weights=np.full(n, 1.0 / n), orientation="horizontal",
                      histtype="step", color=c, lw=1.8)
            side.axhline(median, color=c, ls="--", lw=1.0)
    ax.set_xlabel(D_RATIO)
    ax.set_ylabel("pocket angle [°]")
    ax.set_ylim(0.0, 92.0)
    side.set_xlabel("fraction of grains\nper 5° [-]")
    side.set_title("distribution\n(dashed: median)", fontsize="medium")
    ax.set_title(f"Pocket angle against grain size: {names_title(s[0] for s in series)}")
    ax.legend(fontsize="small", framealpha=0.85, loc="upper right")
    return _save(fig, path)


def hiding_pocket_figure(path, run_label, tilt_label, angle, hiding, d_ratio) -> Path:
    """fig12: hiding ratio against pocket angle [degree], one point per
    grain with both defined; marker area proportional to the diameter."""
    fig, ax = _figure()
    scale = 40.0  # points^2 per D50
    ok = np.isfinite(angle) & np.isfinite(hiding)
    ax.scatter(angle[ok], hiding[ok], s=scale * d_ratio[ok], color="C2", alpha=0.6, edgecolors="k",
               linewidths=0.4, label=f"grains (n = {int(ok.sum())})")
    handles = ax.get_legend_handles_labels()[0]
    for r in (0.5, 1.0, 2.0):
        handles.append(Line2D([], [], ls="none", marker="o", color="C2", mec="k", alpha=0.6,
                              markersize=math.sqrt(scale * r), label=f"D = {r:g} D50"))
    ax.set_xlabel(f"pocket angle [°], tilt test {tilt_label}")
    ax.set_ylabel(HIDING)
    ax.set_title(f"Hiding of {run_label} against pocket angle\n(tilt test {tilt_label}; "
                 "marker area proportional to D)")
    ax.legend(handles=handles, fontsize="small", framealpha=0.85)
    return _save(fig, path)


def amplitude_figure(path, points, title=None) -> Path:
    """fig13: phi_s_mean against the amplitude of a sinusoidal forcing as a
    fraction of its mean; ``points``: (label, amplitude, phi_s_mean), or
    with a fourth entry, the standard error of an ensemble's mean (error
    bars of one standard error)."""
    fig, ax = _figure()
    pts = sorted(points, key=lambda p: p[1])
    amps = np.array([p[1] for p in pts])
    phis = np.array([p[2] for p in pts])
    errs = np.array([p[3] if len(p) > 3 else np.nan for p in pts])
    ensembles = bool(np.isfinite(errs).any())
    ax.errorbar(amps, phis, yerr=np.where(np.isfinite(errs), errs, 0.0) if ensembles else None,
                fmt="-o", color="C0", mec="k", ms=8, capsize=3,
                label="bedsim runs, forcing.kind: sinusoid"
                + (" (ensemble means ± 1 s.e.)" if ensembles else ""))
    for label, amp, phi, *_se in ([] if ensembles else pts):  # an ensemble's label is its x
        ax.annotate(label, (amp, phi), textcoords="offset points", xytext=(6, 6), fontsize="small")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.margins(0.15)  # room for the annotations
    ax.set_xlabel("forcing amplitude / mean forcing velocity [-] (forcing.amplitude)")
    ax.set_ylabel(f"mean transport rate {PHI} [-] (Eq. 52)")
    ax.set_title("Mean transport against forcing amplitude"
                 + (f"\n{title}" if title else ": " + names_title(p[0] for p in pts)))
    ax.legend(fontsize="small", framealpha=0.85)
    return _save(fig, path)
