"""Result snapshots: every array of a set of runs and of a small study, to prove that a refactoring
changed no number.

``snapshot.py save DIR`` writes one netCDF file per configuration (and the study's store arrays
and ``sensitivity.nc``) to DIR; ``snapshot.py compare DIR`` runs the same again and compares every
data variable and coordinate bit for bit (attributes that record when and where a run was made,
such as the git hash, are not compared).  Run from the project root:
``.venv/bin/python benchmarks/snapshot.py save /tmp/before`` on the old commit, then
``... compare /tmp/before`` on the new one.  Exit status 1 if anything differs.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

import vbi
from vbi.study import compose_study, load_study, run_study

# solvers x bridge types x contact laws x vehicles x profiles, each at least once
CASES = {
    "moving_force_beam": ["vehicle=moving_force", "solver=moving_load"],
    "sprung_coupled": ["vehicle=sprung_mass", "solver=coupled"],
    "sprung_lagrange": ["vehicle=sprung_mass", "solver=lagrange"],
    "sprung_embs": ["vehicle=sprung_mass", "solver=embs"],
    "sprung_asymptotic": ["vehicle=sprung_mass", "solver=asymptotic"],
    "railcar_class5": ["vehicle=rail_car_10dof", "track=class5", "speed_kmh=200"],
    "railcar_hertz_fra4": ["vehicle=rail_car_10dof", "track=fra4", "vehicle.contact=hertz", "speed_kmh=150"],
    "railcar_linear_lagrange": ["vehicle=rail_car_10dof", "track=class6", "vehicle.contact=linear",
                                "solver=lagrange", "speed_kmh=180"],
    "halfcar_iso_c": ["vehicle=half_car", "track=iso8608_c", "bridge=hsr_25m", "speed_kmh=80"],
    "quarter_bump": ["vehicle=quarter_car", "track=bump", "speed_kmh=60"],
    "train_3span": ["vehicle=train", "bridge=continuous_3span", "speed_kmh=250"],
    "hslm_a1_40m": ["vehicle=hslm_a1", "bridge=hsr_40m", "speed_kmh=300"],
    "beam3d_railcar": ["vehicle=rail_car_10dof", "bridge=twin_track_30m_3d", "speed_kmh=200", "track=german_low"],
    "beam3d_moving_force": ["vehicle=moving_force", "bridge=twin_track_30m_3d", "solver=moving_load",
                            "speed_kmh=300"],
    "imported_railcar": ["vehicle=rail_car_10dof", "bridge=imported_example", "speed_kmh=160"],
    "continuous_2x25_csv": ["vehicle=sprung_mass", "bridge=continuous_2x25m", "track=csv"],
    "elastic_supports_step": ["vehicle=quarter_car", "track=step", "bridge.supports=fixed",
                              "bridge.support_rotational_stiffness=1e9", "bridge.support_stiffness=5e8"],
    "axle_loads_pioneer": ["vehicle=pioneer_train", "speed_kmh=120", "track=german_high"],
}
STUDY = ("sobol_rail_car", ["study.n=8", "study.workers=1", "study.progress=false", "study.report=false"])

# attributes that say when, where (the temporary store path) and by which commit a file was made
VOLATILE = {"verification", "git", "git_commit", "created", "history", "host", "vbi_version", "date", "elapsed_s"}


def _stable(attrs: dict) -> dict:
    return {k: v for k, v in attrs.items() if k not in VOLATILE}


def _arrays(ds: xr.Dataset) -> dict[str, np.ndarray]:
    out = {str(k): np.asarray(ds[k].values) for k in [*ds.data_vars, *ds.coords]}
    out.update({f"attrs.{k}": np.asarray(str(v)) for k, v in _stable(ds.attrs).items()})
    out.update({f"{k}.attrs": np.asarray(str(ds[k].attrs)) for k in [*ds.data_vars, *ds.coords]})
    return out


def _write(target: Path) -> None:
    target.mkdir(parents=True, exist_ok=True)
    for name, overrides in CASES.items():
        ds = vbi.simulate(vbi.compose(overrides))
        ds.attrs = _stable(ds.attrs)
        ds.to_netcdf(target / f"{name}.nc")
        print(f"  {name}: {len(ds.data_vars)} variables")
    with tempfile.TemporaryDirectory() as d:
        run_study(load_study(compose_study(*STUDY)), d)
        st = vbi.open_study(d)
        st.attrs = _stable(st.attrs)
        st.load().to_netcdf(target / "study_store.nc")
        shutil.copy(Path(d) / "sensitivity.nc", target / "study_sensitivity.nc")
        print(f"  study: {len(st.data_vars)} store variables")


def _equal(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
        return False
    if a.dtype.kind in "fc":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare(before: Path) -> int:
    with tempfile.TemporaryDirectory() as d:
        _write(Path(d))
        bad = 0
        for ref in sorted(before.glob("*.nc")):
            with xr.open_dataset(ref) as a, xr.open_dataset(Path(d) / ref.name) as b:
                ra, rb = _arrays(a), _arrays(b)
                for k in sorted(set(ra) | set(rb)):
                    if k not in ra or k not in rb or not _equal(ra[k], rb[k]):
                        bad += 1
                        print(f"DIFFERS {ref.stem}: {k}")
                print(f"{ref.stem}: {len(ra)} arrays compared")
        print("identical" if not bad else f"{bad} arrays differ")
        return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("save", "compare"):
        sys.exit("usage: snapshot.py save|compare DIR")
    if sys.argv[1] == "save":
        _write(Path(sys.argv[2]))
    else:
        sys.exit(compare(Path(sys.argv[2])))
