"""Track-irregularity realizations: every sample of a study run over R realizations of its track.

Irregularities are random, and one seed is one sample of the random process.  With
``study.realizations: R`` > 1, realization ``r`` (0-based) of a sample sets every seed of the
run's ``track`` node (``track.seed`` and the ``seed`` of each item of a list ``track.add``) to
``seed + r``.  The seeds are offset after the factor values are applied, so a factor on the
``track`` preset brings its own seed, and realization 0 is the sample as it is without
realizations.

One Dask task evaluates all R realizations of its samples, so a sample is done or pending as a
whole and the per-sample status, resume and integrity records work as for R = 1.  The store
keeps every realization's outputs (dim ``realization``) and the statistics over them (dim
``statistic``, :data:`STATISTICS`); the sensitivity analysis uses one of them
(``study.statistic``).
"""
from __future__ import annotations

import copy
import math

import numpy as np

from ..validate import ConfigError, get, parse_key, put

#: statistics over the realizations of a sample, in the order of the ``statistic`` coordinate
STATISTICS = ("mean", "std", "min", "quantile", "max")
DEFAULT_STATISTIC = "mean"
DEFAULT_QUANTILE = 0.95
# sample standard deviation (R - 1 in the denominator): the realizations are a sample of the
# track process, and its variance estimate is then unbiased; R = 2 still gives a finite value
STD_DDOF = 1
QUANTILE_METHOD = "linear"   # numpy's default: interpolates between the sorted realizations


def stats_name(output: str) -> str:
    """The store variable holding the statistics of ``output`` over the realizations."""
    return f"{output}_stats"


def statistic_text(statistic: str, realizations: int, quantile: float) -> str:
    """Plain words for the statistic the indices use (logs, sensitivity.nc, the report)."""
    what = {"mean": "mean", "std": f"standard deviation (ddof = {STD_DDOF})", "min": "minimum", "max": "maximum",
            "quantile": f"{quantile:g} quantile ({QUANTILE_METHOD} interpolation)"}[statistic]
    return f"the {what} over the {realizations} track realizations of each sample"


def seed_keys(cfg: dict) -> list[str]:
    """Keys of every seed in a run's ``track`` node: ``track.seed`` and ``track.add[i].seed``
    (a seed given as null counts as none)."""
    track = cfg.get("track")
    if not isinstance(track, dict):
        return []
    keys = ["track.seed"] if track.get("seed") is not None else []
    add = track.get("add")
    if isinstance(add, list):
        keys += [f"track.add[{i}].seed" for i, item in enumerate(add)
                 if isinstance(item, dict) and item.get("seed") is not None]
    return keys


def is_seed_key(key: str) -> bool:
    """Whether a factor key is a seed of the track (``track.seed``, ``track.add[0].seed``)."""
    try:
        parts = parse_key(key)
    except ConfigError:
        return False
    return parts[0] == "track" and parts[-1] == "seed"


def realization_config(cfg: dict, r: int) -> dict:
    """The run configuration of realization ``r`` of a sample (``cfg`` is not changed)."""
    if r == 0:
        return cfg
    out = {**cfg, "track": copy.deepcopy(cfg["track"])}   # only the track node changes
    for key in seed_keys(out):
        put(out, key, get(out, key) + r)
    return out


def statistics(values: np.ndarray, q: float) -> np.ndarray:
    """:data:`STATISTICS` of ``values`` over their last axis, stacked on a new last axis."""
    values = np.asarray(values, dtype=float)
    return np.stack([np.mean(values, axis=-1), np.std(values, axis=-1, ddof=STD_DDOF), np.min(values, axis=-1),
                     np.quantile(values, q, axis=-1, method=QUANTILE_METHOD), np.max(values, axis=-1)], axis=-1)


def check_realizations(st: dict, base: dict, factors: list, model: str) -> tuple[int, str, float]:
    """``(realizations, statistic, quantile)`` of a ``study:`` node, checked against the base
    run and the factors; ConfigError naming the key otherwise."""
    from ..config import preset

    r = st.get("realizations", 1)
    if not isinstance(r, int) or isinstance(r, bool) or r < 1:
        raise ConfigError(f"study.realizations = {r!r}: must be an integer >= 1 (realizations of the track "
                          "irregularities per sample; 1: one, as given)")
    stat = st.get("statistic", DEFAULT_STATISTIC)
    if stat not in STATISTICS:
        raise ConfigError(f"study.statistic = {stat!r}: must be one of {', '.join(STATISTICS)} (the statistic "
                          "over the realizations that the sensitivity indices use)")
    q = st.get("quantile", DEFAULT_QUANTILE)
    if not (isinstance(q, (int, float)) and not isinstance(q, bool) and math.isfinite(q) and 0 < q < 1):
        raise ConfigError(f"study.quantile = {q!r}: must be a number with 0 < q < 1 (e.g. 0.95)")
    if r == 1:
        return r, stat, float(q)
    if model != "vbi":
        raise ConfigError(f"study.realizations = {r}: realizations vary the seeds of the run's track, and "
                          f"study.model = {model!r} has none; use study.realizations=1")
    for f in factors:
        if is_seed_key(f.key):
            raise ConfigError(f"study.factors.{f.name}.key: {f.key!r} is a track seed, and study.realizations = "
                              f"{r} sets the seeds of every sample (realization r uses seed + r): the two would "
                              "clash; drop the factor or use study.realizations=1")
    tracks = [("the base run's track", base.get("track"))]
    tracks += [(f"track preset {lv!r} (factor {f.name})", preset("track", str(lv)))
               for f in factors if f.key == "track" for lv in f.levels]
    seeded = False
    for what, track in tracks:
        for key in seed_keys({"track": track}):
            seed = get({"track": track}, key)
            if not isinstance(seed, int) or isinstance(seed, bool):
                raise ConfigError(f"{key} = {seed!r} in {what}: realizations need an integer seed")
            seeded = True
    if not seeded:
        track = base.get("track")
        kind = track.get("type", "smooth") if isinstance(track, dict) else "smooth"
        raise ConfigError(f"study.realizations = {r}: the track (type {kind}) has no random seed, realizations would "
                          "be identical; choose an irregular track (e.g. track=class4) or give track.seed, a factor "
                          "on the track preset with seeded levels, or study.realizations=1")
    return r, stat, float(q)
