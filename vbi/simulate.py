"""One run, top to bottom: configuration -> system -> solver -> dataset."""
from __future__ import annotations

import json

import xarray as xr
from omegaconf import DictConfig, OmegaConf

from . import __version__
from .config import build_system
from .results import to_dataset
from .solvers import Histories, solve
from .system import System


def simulate(cfg: DictConfig | dict) -> xr.Dataset:
    """Run the configured vehicle–bridge simulation and return its result dataset.

    Parameters
    ----------
    cfg : a configuration from :func:`vbi.compose` (or any DictConfig / dict with the same keys).

    Raises
    ------
    vbi.ConfigError : for an invalid configuration (the message names the key).
    FloatingPointError : if the state becomes non-finite.
    """
    plain = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg
    system, hist = run(plain)
    return to_dataset(system, hist, {
        "solver": plain["solver"]["name"],
        "config": json.dumps(plain),       # the resolved configuration (JSON: cheap to write)
        "vbi_version": __version__,
    })


def run(cfg: dict) -> tuple[System, Histories]:
    """Build and solve a plain (resolved) configuration: the system and the raw histories.

    Studies call this per sample and keep only the arrays they store
    (:func:`vbi.results.result_arrays`), skipping the dataset.
    """
    system = build_system(cfg)
    return system, solve(system, cfg["solver"]["name"])
