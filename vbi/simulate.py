"""One run, top to bottom: configuration -> system -> solver -> dataset."""
from __future__ import annotations

import json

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
    plain = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg
    system = build_system(plain)
    method = plain["solver"]["name"]
    hist = solve(system, method)
    return to_dataset(system, hist, {
        "solver": method,
        "config": json.dumps(plain),       # the resolved configuration (JSON: cheap to write)
        "vbi_version": __version__,
    })
