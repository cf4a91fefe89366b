"""Command-line entry points (thin Hydra apps)."""
from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from .config import CONF_DIR, ConfigError

SUMMARY = [
    ("peak_midspan_displacement", 1e3, "mm"),
    ("peak_static_midspan_displacement", 1e3, "mm"),
    ("daf", 1.0, "-"),
    ("peak_midspan_acceleration", 1.0, "m/s^2"),
    ("peak_midspan_acceleration_unfiltered", 1.0, "m/s^2"),
    ("peak_body_acceleration", 1.0, "m/s^2"),
    ("max_contact_gap", 1.0, "m"),
]


def summary_table(ds) -> str:
    """A short plain-text table of the run's scalar results."""
    head = (f"vbi-run: {ds.attrs['vehicle']} at {float(ds.speed) * 3.6:g} km/h, solver {ds.attrs['solver']}, "
            f"dt = {ds.attrs['time_step']:.3g} s, {ds.time.size} steps, bridge {ds.attrs['bridge_reduction']} "
            f"({ds.attrs['bridge_n_dofs']} DOFs, {ds.attrs['bridge_n_elements']} elements)")
    rows = [f"  {name:<38s} {float(ds[name]) * scale:>12.5g} {unit}" for name, scale, unit in SUMMARY]
    rows.append(f"  {'en_cutoff_frequency':<38s} {float(ds.en_cutoff_frequency):>12.5g} Hz")
    return "\n".join([head, *rows])


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def _run(cfg: DictConfig) -> None:
    from .simulate import simulate

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        ds = simulate(cfg)
    except (ConfigError, FloatingPointError) as exc:
        print(f"vbi-run: error: {exc}", file=sys.stderr)
        sys.exit(2)
    out = run_dir / "result.nc"
    ds.to_netcdf(out, engine="h5netcdf")
    print(summary_table(ds))
    print(f"  result: {out}")


def run() -> None:
    """``vbi-run``: simulate one configuration and write ``result.nc`` in the Hydra run dir."""
    _run()
