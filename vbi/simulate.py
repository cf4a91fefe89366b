"""One run, top to bottom: configuration -> system -> solver -> dataset."""
from __future__ import annotations

import xarray as xr
from omegaconf import DictConfig, OmegaConf

from . import __version__
from .config import build_system
from .results import to_dataset
from .solvers import solve


def simulate(cfg: DictConfig) -> xr.Dataset:
    """Run the configured vehicle–bridge simulation and return its result dataset.

    Parameters
    ----------
    cfg : a configuration from :func:`vbi.compose` (or any DictConfig with the same keys).

    Raises
    ------
    vbi.ConfigError : for an invalid configuration (the message names the key).
    FloatingPointError : if the state becomes non-finite.
    """
    system = build_system(cfg)
    method = cfg.solver.name
    hist = solve(system, method)
    return to_dataset(system, hist, {
        "solver": method,
        "config": OmegaConf.to_yaml(cfg),
        "vbi_version": __version__,
    })
