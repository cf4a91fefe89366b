"""Report figures, one function per kind, drawn on ``matplotlib.figure.Figure`` objects (no
pyplot state, Agg canvas): a consistent style, labelled axes with units, sizes readable at
report width (about 16 cm)."""
from __future__ import annotations

import io
import math
import re

import numpy as np
import xarray as xr
from matplotlib import rc_context
from matplotlib.figure import Figure

STYLE = {
    "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3,
    "axes.spines.top": False, "axes.spines.right": False, "lines.linewidth": 1.2,
    "savefig.dpi": 90, "svg.fonttype": "none", "figure.constrained_layout.use": True,
}
WIDTH = 7.0   # inches
LINESTYLES = ("-", "--", "-.", ":")
# display units: SI quantities shown at engineering scale
DISPLAY = {"m": (1e3, "mm"), "N": (1e-3, "kN"), "m s-2": (1.0, "m/s²"), "km/h": (1.0, "km/h"),
           "m s-1": (3.6, "km/h"), "1": (1.0, ""), "N m-1": (1e-3, "kN/m"), "N s m-1": (1e-3, "kN s/m"),
           "kg": (1e-3, "t"), "rad": (1e3, "mrad"), "rad s-2": (1.0, "rad/s²")}


def display(units: str) -> tuple[float, str]:
    """Scale and label of a unit for plots."""
    return DISPLAY.get(units, (1.0, units))


def label(name: str, units: str, wrap: bool = False) -> str:
    _, u = display(units)
    sep = "\n" if wrap else " "
    return f"{name.replace('_', ' ')}{sep}[{u}]" if u else name.replace("_", " ")


def new_figure(n_panels: int, ncols: int = 2, height: float = 2.3) -> tuple[Figure, list]:
    nrows = math.ceil(n_panels / ncols)
    fig = Figure(figsize=(WIDTH, height * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return fig, list(axes[:n_panels])


def render(fig: Figure) -> dict[str, bytes]:
    """The figure as ``{"png": bytes, "svg": bytes}`` (the report writes them with its text)."""
    out = {}
    with rc_context(STYLE):
        for fmt in ("png", "svg"):
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt)
            out[fmt] = buf.getvalue()
    return out


def styled(fn):
    """Draw under the report style."""
    def wrapper(*args, **kwargs):
        with rc_context(STYLE):
            return fn(*args, **kwargs)
    wrapper.__name__, wrapper.__doc__ = fn.__name__, fn.__doc__
    return wrapper


@styled
def sobol_bars(sens: xr.Dataset) -> Figure:
    """First-order and total Sobol indices with confidence intervals, one panel per output."""
    outs = list(sens.output.values)
    params = [str(p) for p in sens.parameter.values]
    fig, axes = new_figure(len(outs), ncols=2, height=2.6)
    x = np.arange(len(params))
    for ax, o in zip(axes, outs):
        s = sens.sel(output=o)
        ax.bar(x - 0.2, s.S1, 0.4, yerr=s.S1_conf, capsize=2, label="S1 (first order)", color="#4c72b0")
        ax.bar(x + 0.2, s.ST, 0.4, yerr=s.ST_conf, capsize=2, label="ST (total)", color="#dd8452")
        ax.set_xticks(x, [p.replace("_", " ") for p in params], rotation=40, ha="right")
        ax.set_ylim(min(-0.05, float(np.nanmin(s.S1 - s.S1_conf))), max(1.05, float(np.nanmax(s.ST + s.ST_conf))))
        ax.set_title(str(o).replace("_", " "))
        ax.set_ylabel("Sobol index [-]")
    axes[0].legend(loc="upper right")
    return fig


@styled
def convergence(sens: xr.Dataset) -> Figure:
    """Total (solid) and first-order (dashed) indices against the number of runs."""
    outs = list(sens.output.values)
    fig, axes = new_figure(len(outs), ncols=2, height=2.4)
    runs = sens.n_runs.values
    colors = [f"C{i}" for i in range(sens.sizes["parameter"])]
    for ax, o in zip(axes, outs):
        s = sens.sel(output=o)
        for c, p in zip(colors, sens.parameter.values):
            ax.plot(runs, s.ST_convergence.sel(parameter=p), "-o", ms=3, color=c, label=str(p).replace("_", " "))
            ax.plot(runs, s.S1_convergence.sel(parameter=p), "--", color=c)
        ax.set_xscale("log", base=2)
        ax.set_xlabel("model runs")
        ax.set_ylabel("index [-]")
        ax.set_title(str(o).replace("_", " "))
    _legend_below(fig, axes[0])
    return fig


@styled
def morris(sens: xr.Dataset) -> Figure:
    """Morris screening: mu* against sigma per output, factors labelled."""
    outs = list(sens.output.values)
    fig, axes = new_figure(len(outs), ncols=2, height=2.6)
    for ax, o in zip(axes, outs):
        s = sens.sel(output=o)
        ax.scatter(s.mu_star, s.sigma, s=14)
        for p in sens.parameter.values:
            ax.annotate(str(p).replace("_", " "), (float(s.mu_star.sel(parameter=p)), float(s.sigma.sel(parameter=p))),
                        fontsize=7, xytext=(3, 2), textcoords="offset points")
        ax.set_xlabel("μ* (mean |elementary effect|)")
        ax.set_ylabel("σ")
        ax.set_title(str(o).replace("_", " "))
    return fig


MAX_SCATTER = 1500   # points drawn per panel: beyond this a scatter shows no more, only costs bytes


@styled
def scatter(ds: xr.Dataset, output: str, factors: list[str]) -> Figure:
    """One output against each factor (at most MAX_SCATTER samples, a fixed random subset)."""
    if ds.sizes["sample"] > MAX_SCATTER:
        keep = np.sort(np.random.default_rng(0).choice(ds.sizes["sample"], MAX_SCATTER, replace=False))
        ds = ds.isel(sample=keep)
    fig, axes = new_figure(len(factors), ncols=4, height=1.9)
    ys, yu = display(ds[output].attrs.get("units", "1"))
    y = ds[output].values * ys
    for ax, f in zip(axes, factors):
        xs, _ = display(ds[f].attrs.get("units", "1"))
        xv = ds[f].values
        xv = xv * xs if xv.dtype.kind in "fi" else xv
        # opaque dots: a few colours compress far better than alpha-blended ones
        ax.scatter(xv, y, s=1.5, linewidths=0, rasterized=True, color="#4c72b0")
        ax.set_xlabel(label(f, ds[f].attrs.get("units", "1"), wrap=True))
    for ax in axes[::4]:
        ax.set_ylabel(label(output, ds[output].attrs.get("units", "1")))
    fig.suptitle(output.replace("_", " "), fontsize=9)
    return fig


MAX_LINES = 12   # more combinations of the other factors than this: their range, not one line each


def combinations(ds: xr.Dataset, others: list[str]) -> list[tuple]:
    """The values of the factors ``others`` of each sample (one tuple per sample)."""
    return [tuple(ds[o].values[i] for o in others) for i in range(ds.sizes["sample"])]


@styled
def response_vs_factor(ds: xr.Dataset, factor: str, outputs: list[str], others: list[str],
                       resonances: list[tuple[str, float]] | None = None) -> Figure:
    """Grid designs: each output against one factor, one line per combination of the others (more
    than :data:`MAX_LINES` of them: the largest, the median and the range over them)."""
    fig, axes = new_figure(len(outputs), ncols=2, height=2.4)
    xs, _ = display(ds[factor].attrs.get("units", "1"))
    keys = combinations(ds, others)
    groups = sorted(set(keys), key=str)
    numeric = ds[factor].values.dtype.kind in "fi"
    for ax, out in zip(axes, outputs):
        ys, _ = display(ds[out].attrs.get("units", "1"))
        if len(groups) > MAX_LINES:
            _range_over_others(ax, ds[factor].values, ds[out].values * ys, xs, numeric, others, len(groups))
        else:
            for g in groups:
                idx = [i for i, k in enumerate(keys) if k == g]
                xv = ds[factor].values[idx]
                order = np.argsort(xv) if numeric else np.arange(len(idx))
                xplot = xv[order] * xs if numeric else xv[order]
                name = ", ".join(f"{o} = {_fmt(v)}" for o, v in zip(others, g)) or None
                ax.plot(xplot, ds[out].values[idx][order] * ys, marker="o", ms=3,
                        ls=LINESTYLES[groups.index(g) % 4], label=name)
        if not numeric:
            ax.tick_params(axis="x", labelrotation=45)
        for text, v in resonances or []:
            ax.axvline(v, color="0.4", ls=":", lw=1)
            ax.annotate(text, (v, 1), xycoords=("data", "axes fraction"), fontsize=7, rotation=90,
                        va="top", ha="right", color="0.3")
        ax.set_xlabel(label(factor, ds[factor].attrs.get("units", "1")))
        ax.set_ylabel(label(out, ds[out].attrs.get("units", "1")))
    if len(groups) > 1:
        _legend_below(fig, axes[0])
    return fig


def _range_over_others(ax, x: np.ndarray, y: np.ndarray, xs: float, numeric: bool, others: list[str],
                       n: int) -> None:
    """Per value of the factor, the largest, the median and the range of ``y`` over the ``n``
    combinations of the other factors (failed samples, NaN, left out)."""
    levels = np.unique(x)
    if not numeric:       # natural order: hslm_a2 before hslm_a10
        levels = np.array(sorted(levels, key=lambda v: [int(t) if t.isdigit() else t
                                                        for t in re.split(r"(\d+)", str(v))]))
    rows = [y[x == v] for v in levels]
    rows = [r[np.isfinite(r)] for r in rows]
    keep = [i for i, r in enumerate(rows) if r.size]
    pos = levels[keep] * xs if numeric else np.arange(levels.size)[keep]
    hi = np.array([rows[i].max() for i in keep])
    lo = np.array([rows[i].min() for i in keep])
    mid = np.array([np.median(rows[i]) for i in keep])
    over = ", ".join(others)
    ax.fill_between(pos, lo, hi, color="C0", alpha=0.2, lw=0, label=f"range over {over} ({n} combinations)")
    ax.plot(pos, hi, marker="o", ms=3, color="C0", label=f"largest over {over}")
    ax.plot(pos, mid, ls="--", color="C0", label="median")
    if not numeric:
        ax.set_xticks(np.arange(levels.size), [str(v) for v in levels])


def _fmt(v) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}"
    return str(v)


@styled
def histories(panels: list[tuple[str, str, np.ndarray, list[tuple[str, np.ndarray]]]]) -> Figure:
    """Time histories: ``panels`` of (title, units, time, [(label, values), ...])."""
    fig, axes = new_figure(len(panels), ncols=2, height=2.2)
    for ax, (title, units, t, lines) in zip(axes, panels):
        s, _ = display(units)
        for k, (name, y) in enumerate(lines):
            # dashes and thinning lines keep coinciding curves (e.g. coupled and lagrange) visible
            ax.plot(t, np.asarray(y) * s, label=name, ls=LINESTYLES[k % 4], lw=1.6 - 0.25 * (k % 4))
        ax.set_xlabel("time [s]")
        ax.set_title(title.replace("_", " "))
        ax.set_ylabel(f"[{display(units)[1] or '-'}]")
    if len(panels[0][3]) > 1:
        _legend_below(fig, axes[0])
    return fig


@styled
def panels_with_legends(panels: list[tuple[str, str, np.ndarray, list[tuple[str, np.ndarray]]]],
                        ncols: int = 2) -> Figure:
    """Time histories like :func:`histories`, each panel with its own legend (panels whose lines
    differ, such as an expansion's terms and its errors)."""
    fig, axes = new_figure(len(panels), ncols=ncols, height=2.4)
    for ax, (title, units, t, lines) in zip(axes, panels):
        s, u = display(units)
        for k, (name, y) in enumerate(lines):
            ax.plot(t, np.asarray(y) * s, label=name, ls=LINESTYLES[k % 4], lw=1.6 - 0.25 * (k % 4))
        ax.set_xlabel("time [s]")
        ax.set_title(title.replace("_", " "), fontsize="small")
        ax.set_ylabel(f"[{u or '-'}]")
        ax.legend(fontsize="x-small", loc="best")
    return fig


def _legend_below(fig: Figure, ax) -> None:
    """One legend for all panels, under them (a legend inside a panel hides data)."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=7)


MAX_SPREAD = 300   # samples drawn per panel of the realization spread: error bars of more overlap


@styled
def realization_spread(ds: xr.Dataset, outputs: list[str], against: dict[str, str]) -> Figure:
    """Spread over the track realizations: per sample the mean (dot), ± one standard deviation
    (thick bar) and the min-max range (thin bar) of each output, against the factor
    ``against[output]``.  ``ds`` holds ``<output>_stats`` on (sample, statistic)."""
    if ds.sizes["sample"] > MAX_SPREAD:
        keep = np.sort(np.random.default_rng(0).choice(ds.sizes["sample"], MAX_SPREAD, replace=False))
        ds = ds.isel(sample=keep)
    fig, axes = new_figure(len(outputs), ncols=2, height=2.4)
    for ax, out in zip(axes, outputs):
        f = against[out]
        st = ds[f"{out}_stats"]
        ys, _ = display(st.attrs.get("units", "1"))
        mean, std, lo, hi = (st.sel(statistic=k).values * ys for k in ("mean", "std", "min", "max"))
        xv = ds[f].values
        levels = np.unique(xv)
        rng = np.random.default_rng(1)
        if xv.dtype.kind in "fi":
            xs, _ = display(ds[f].attrs.get("units", "1"))
            x = xv.astype(float) * xs
            if 1 < levels.size <= 12:
                # a few levels (a grid): the samples of a level spread sideways so their bars stay apart
                x = x + rng.uniform(-0.2, 0.2, x.size) * float(np.min(np.diff(levels))) * xs
        else:
            idx = np.searchsorted(levels, xv)
            x = idx + rng.uniform(-0.25, 0.25, idx.size)
            ax.set_xticks(np.arange(levels.size), [_fmt(v) for v in levels])
        ax.vlines(x, lo, hi, color="0.6", lw=0.6)
        ax.plot(np.r_[x, x], np.r_[lo, hi], "_", ms=4, color="0.5", label="min, max")
        ax.errorbar(x, mean, yerr=std, fmt="o", ms=2.5, lw=1.2, color="#4c72b0", label="mean ± 1 std")
        ax.set_xlabel(label(f, ds[f].attrs.get("units", "1")))
        ax.set_ylabel(label(out, st.attrs.get("units", "1"), wrap=True))
    _legend_below(fig, axes[0])
    return fig


@styled
def envelope(speeds: dict[str, np.ndarray], values: dict[str, dict[str, np.ndarray]],
             limits: dict[str, list[tuple[str, float]]], resonances: dict[str, list[float]],
             units: dict[str, str]) -> Figure:
    """The EN 1991-2 envelopes: each output (panel) against speed [km/h], one line per train,
    with its limits (horizontal lines) and each train's first resonance speeds (ticks at the top)."""
    outputs = list(values)
    fig, axes = new_figure(len(outputs), ncols=1, height=2.6)
    cmap = _train_colours(list(speeds))
    for ax, out in zip(axes, outputs):
        ys, _ = display(units[out])
        for train, v in speeds.items():
            order = np.argsort(v)
            ax.plot(v[order], values[out][train][order] * ys, lw=1, color=cmap[train], label=train)
            for vr in resonances.get(train, []):
                ax.plot([vr], [1.0], marker="v", ms=4, color=cmap[train], transform=ax.get_xaxis_transform(),
                        clip_on=False)
        for text, lim in limits.get(out, []):
            ax.axhline(lim * ys, color="0.2", ls="--", lw=1)
            ax.annotate(text, (0.005, lim * ys), xycoords=("axes fraction", "data"), fontsize=7, va="bottom")
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel(label(out, units[out], wrap=True))
    _legend_below(fig, axes[-1])
    return fig


def _train_colours(names: list[str]) -> dict[str, tuple]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {n: cmap(i % 10) for i, n in enumerate(names)}
