"""Sensitivity indices from a finished design (SALib ``analyze``), as one xarray dataset.

Sobol: first-order ``S1``, total ``ST`` (and second-order ``S2``) with bootstrap confidence
half-widths, plus their convergence over nested sample sizes: the first ``m (D + 2)`` rows of
a Sobol design of base size ``N`` are the design of base size ``m`` (m a power of 2), so the
indices can be re-estimated from prefixes of the same runs.  Morris: ``mu``, ``mu_star``
(with its confidence half-width) and ``sigma``.
"""
from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from .design import Factor, problem

CONF_LEVEL = 0.95
N_RESAMPLES = 200


def _outputs_usable(Y: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Drop outputs that cannot be analysed (non-finite or constant), with the reason."""
    keep, skipped = {}, {}
    for name, y in Y.items():
        y = np.asarray(y, dtype=float)
        if not np.all(np.isfinite(y)):
            skipped[name] = f"{int(np.sum(~np.isfinite(y)))} non-finite values"
        elif np.ptp(y) <= 1e-12 * max(np.max(np.abs(y)), 1e-300):
            skipped[name] = "constant over the design"
        else:
            keep[name] = y
    return keep, skipped


def _sobol(prob: dict, y: np.ndarray, second_order: bool, seed: int) -> dict:
    from SALib.analyze import sobol

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # SALib warns on small N; the CI shows it
        return sobol.analyze(prob, y, calc_second_order=second_order, num_resamples=N_RESAMPLES,
                             conf_level=CONF_LEVEL, seed=seed)


def analyze(design: str, factors: list[Factor], X: np.ndarray, Y: dict[str, np.ndarray], *,
            second_order: bool = False, seed: int = 0, morris_levels: int = 4,
            units: dict[str, str] | None = None) -> xr.Dataset:
    """Sensitivity dataset of a design's outputs (dims ``output``, ``parameter``).

    Parameters
    ----------
    design : ``sobol`` or ``morris`` (other designs have no estimator here).
    X : the design matrix in design space; Y : output name -> values per sample.
    """
    prob = problem(factors)
    names = prob["names"]
    Y, skipped = _outputs_usable(Y)
    if not Y:
        raise ValueError(f"no output can be analysed: {skipped}")
    outs = list(Y)
    coords = {"output": outs, "parameter": names}
    ds = xr.Dataset(coords=coords)
    if design == "sobol":
        res = {o: _sobol(prob, Y[o], second_order, seed) for o in outs}
        for key, long in (("S1", "first-order Sobol index"), ("ST", "total-order Sobol index")):
            ds[key] = (("output", "parameter"), np.array([res[o][key] for o in outs]),
                       {"units": "1", "long_name": long})
            ds[f"{key}_conf"] = (("output", "parameter"), np.array([res[o][f"{key}_conf"] for o in outs]),
                                 {"units": "1", "long_name": f"{long}, {CONF_LEVEL:.0%} confidence half-width"})
        if second_order:
            ds = ds.assign_coords(parameter_2=("parameter_2", names))
            for key, long in (("S2", "second-order Sobol index"),
                              ("S2_conf", f"second-order Sobol index, {CONF_LEVEL:.0%} confidence half-width")):
                ds[key] = (("output", "parameter", "parameter_2"), np.array([res[o][key] for o in outs]),
                           {"units": "1", "long_name": long})
        conv = convergence(factors, Y, second_order=second_order, seed=seed, full=res)
        ds = ds.merge(conv)
    elif design == "morris":
        from SALib.analyze import morris

        res = {o: morris.analyze(prob, X, Y[o], num_resamples=N_RESAMPLES, conf_level=CONF_LEVEL,
                                 num_levels=morris_levels, seed=seed) for o in outs}
        out_units = units or {}
        for key, long in (("mu", "Morris mean elementary effect"),
                          ("mu_star", "Morris mean absolute elementary effect"),
                          ("mu_star_conf", f"Morris mu_star, {CONF_LEVEL:.0%} confidence half-width"),
                          ("sigma", "Morris standard deviation of the elementary effects")):
            ds[key] = (("output", "parameter"), np.array([np.asarray(res[o][key], float) for o in outs]),
                       {"units": "output units per factor unit", "long_name": long})
        ds["output_units"] = ("output", [out_units.get(o, "1") for o in outs],
                              {"units": "1", "long_name": "units of each output"})
    else:
        raise ValueError(f"design {design!r}: sensitivity indices need a sobol or morris design")
    ds.attrs.update({"design": design, "conf_level": CONF_LEVEL, "num_resamples": N_RESAMPLES,
                     "seed": seed, "skipped_outputs": "; ".join(f"{k}: {v}" for k, v in skipped.items())})
    return ds


def nested_sizes(n: int, min_n: int = 8) -> list[int]:
    """Powers of two from ``min_n`` (or ``n`` if smaller) up to ``n``."""
    sizes = [m for m in (2 ** k for k in range(int(np.log2(n)) + 1)) if m >= min(min_n, n)]
    return sizes


def convergence(factors: list[Factor], Y: dict[str, np.ndarray], *, second_order: bool = False,
                seed: int = 0, min_n: int = 8, full: dict | None = None) -> xr.Dataset:
    """Sobol indices re-estimated on nested prefixes of the design (dim ``n_base``).

    ``full``: SALib results of the whole design per output, if already computed (reused for
    the last row instead of analysing the whole design again).
    """
    prob = problem(factors)
    d = len(factors)
    rows = 2 * d + 2 if second_order else d + 2
    n = len(next(iter(Y.values()))) // rows
    sizes = nested_sizes(n, min_n)
    outs = list(Y)
    data = {k: np.full((len(sizes), len(outs), d), np.nan) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    for i, m in enumerate(sizes):
        for j, o in enumerate(outs):
            y = Y[o][: m * rows]
            if np.ptp(y) <= 0:
                continue
            res = full[o] if full is not None and m == n else _sobol(prob, y, second_order, seed)
            for k in data:
                data[k][i, j] = res[k]
    long = {"S1": "first-order Sobol index", "ST": "total-order Sobol index"}
    ds = xr.Dataset(coords={"n_base": ("n_base", sizes, {"units": "1", "long_name": "base sample size N"}),
                            "n_runs": ("n_base", [m * rows for m in sizes],
                                       {"units": "1", "long_name": "model runs of the nested design"}),
                            "output": outs, "parameter": prob["names"]})
    for k, arr in data.items():
        base = k.split("_")[0]
        text = long[base] + (f", {CONF_LEVEL:.0%} confidence half-width" if k.endswith("conf") else "")
        ds[f"{k}_convergence"] = (("n_base", "output", "parameter"), arr,
                                  {"units": "1", "long_name": f"{text} against sample size"})
    return ds


def convergence_table(sens: xr.Dataset, output: str) -> str:
    """Plain-text table of S1/ST against N for one output."""
    if "S1_convergence" not in sens:
        return ""
    params = list(sens.parameter.values)
    head = f"{'N':>6s} {'runs':>7s}  " + "  ".join(f"{p[:14]:>14s}" for p in params)
    lines = [f"{output}: S1 / ST against sample size", head]
    for i, m in enumerate(sens.n_base.values):
        s1 = sens.S1_convergence.sel(output=output).values[i]
        st = sens.ST_convergence.sel(output=output).values[i]
        lines.append(f"{m:>6d} {int(sens.n_runs.values[i]):>7d}  "
                     + "  ".join(f"{a:>6.3f}/{b:<7.3f}" for a, b in zip(s1, st)))
    return "\n".join(lines)
