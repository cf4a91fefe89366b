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


@hydra.main(config_path=str(CONF_DIR), config_name="study", version_base="1.3")
def _study(cfg: DictConfig) -> None:
    from .study import load_study, run_study
    from .study.runner import SENSITIVITY
    from .study.store import STORE, read_region

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        spec = load_study(cfg)
        ds = run_study(spec, run_dir)
    except ConfigError as exc:
        print(f"vbi-study: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(f"vbi-study: interrupted; finished batches are kept in {run_dir}: run the same command "
              "again to resume", file=sys.stderr)
        sys.exit(130)
    status = read_region(run_dir / STORE, ["status"], 0, ds.sizes["sample"])["status"]   # no dask compute
    print(f"vbi-study: {spec.name}: {int((status == 1).sum())}/{status.size} samples done, "
          f"{int((status == -1).sum())} failed ({spec.design} design, {len(spec.factors)} factors)")
    print(f"  store: {run_dir / STORE}   (vbi.open_study({str(run_dir)!r}))")
    if (run_dir / SENSITIVITY).exists():
        print(f"  sensitivity: {run_dir / SENSITIVITY}")
    if spec.report:
        from .report import build_report

        print(f"  report: {build_report(run_dir)}")


def study() -> None:
    """``vbi-study study=<name>``: run or resume a parametric study in the Hydra run dir."""
    from .study import register_studies

    try:
        register_studies()
    except ConfigError as exc:
        print(f"vbi-study: error: {exc}", file=sys.stderr)
        sys.exit(2)
    _study()


def report(argv: list[str] | None = None) -> None:
    """``vbi-report <run dir>``: figures, report.md and report.html of a study or a run."""
    import argparse

    parser = argparse.ArgumentParser(prog="vbi-report", description=report.__doc__)
    parser.add_argument("run_dir", help="a vbi-study run dir (study.zarr) or a vbi-run dir (result.nc)")
    parser.add_argument("--out", help="write the report here instead of into the run dir")
    args = parser.parse_args(argv)
    from .report import build_report

    try:
        out = build_report(args.run_dir, args.out)
    except FileNotFoundError as exc:
        print(f"vbi-report: error: {exc}", file=sys.stderr)
        sys.exit(2)
    print(f"vbi-report: {out}")
    print(f"  markdown: {out.with_suffix('.md')}   figures: {out.parent / 'figures'}")
