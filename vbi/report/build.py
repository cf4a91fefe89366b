"""Assemble a report from a run dir: ``report.md``, a self-contained ``report.html`` (figures
embedded as base64 PNG) and ``figures/*.png|svg``.

A report is a list of blocks (headings, paragraphs, tables, figures) rendered twice, so the
Markdown and the HTML always say the same thing.

Inputs are checked before anything is written: a damaged or foreign ``result.nc``,
``study.zarr`` or ``sensitivity.nc`` stops the report with one :class:`vbi.ConfigError` naming
the file and what is wrong.  Every output file is written to a temporary name next to it and
moved into place at the end, so a report that fails leaves an earlier one as it was.
"""
from __future__ import annotations

import base64
import html
import json
import logging
import math
import os
import secrets
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from .. import __version__
from ..analytic import resonance_speeds as analytic_resonances
from ..collect import ResultError, open_netcdf, open_result
from ..results import VARIABLES
from ..rundir import make_dirs
from ..validate import ConfigError
from . import figures as fg
from .checks import DECK_LIMITS, engineering_checks, phi2
from .checks import HEADER as CHECK_HEADER

log = logging.getLogger("vbi.report")
FIGURES = "figures"
MAX_HISTORY_SAMPLES = 8
STUDY_STORE = "study.zarr"
RUN_RESULT = "result.nc"
SENSITIVITY = "sensitivity.nc"
# what a run report draws on whatever the vehicle (the rest is shown where present)
RUN_VARIABLES = ("time", "speed", "en_cutoff_frequency", "midspan_displacement", "static_midspan_displacement",
                 "midspan_acceleration_en")


@dataclass
class Report:
    """Blocks of a report and the folder its figures go to."""

    folder: Path
    title: str
    blocks: list = field(default_factory=list)
    files: dict[str, bytes] = field(default_factory=dict)   # figure files, by path in the folder

    def h(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", header, rows))

    def figure(self, fig, name: str, caption: str) -> None:
        for fmt, data in fg.render(fig).items():
            self.files[f"{FIGURES}/{name}.{fmt}"] = data
        self.blocks.append(("fig", f"{FIGURES}/{name}.png", caption))

    # ------------------------------------------------------------------ rendering
    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b[0] == "h":
                out += [f"{'#' * b[1]} {b[2]}", ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "table":
                out += ["| " + " | ".join(b[1]) + " |", "|" + "---|" * len(b[1])]
                out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in b[2]] + [""]
            else:
                rel = b[1]
                out += [f"![{b[2]}]({rel})", "", f"*{b[2]}* ([SVG]({rel[:-4]}.svg))", ""]
        return "\n".join(out)

    def html(self) -> str:
        body = [f"<h1>{html.escape(self.title)}</h1>"]
        for b in self.blocks:
            if b[0] == "h":
                body.append(f"<h{b[1]}>{html.escape(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                body.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "table":
                head = "".join(f"<th>{html.escape(c)}</th>" for c in b[1])
                rows = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in b[2])
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
            else:
                data = base64.b64encode(self.files[b[1]]).decode()
                body.append(f'<figure><img alt="{html.escape(b[2])}" src="data:image/png;base64,{data}">'
                            f"<figcaption>{html.escape(b[2])}</figcaption></figure>")
        css = ("body{font-family:system-ui,sans-serif;max-width:52rem;margin:2rem auto;padding:0 1rem;"
               "color:#222;line-height:1.45}table{border-collapse:collapse;margin:0.5rem 0 1rem;font-size:0.9rem}"
               "td,th{border:1px solid #ccc;padding:0.2rem 0.5rem;text-align:left}th{background:#f3f3f3}"
               "img{max-width:100%}figure{margin:1rem 0}figcaption{font-size:0.85rem;color:#555}"
               "code{background:#f3f3f3;padding:0 0.2rem}")
        return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(self.title)}"
                f"</title><style>{css}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")

    def write(self) -> Path:
        """Write the figures, ``report.md`` and ``report.html`` (last); return the HTML path."""
        write_files(self.folder, {**self.files, "report.md": self.markdown().encode(),
                                  "report.html": self.html().encode()})
        return self.folder / "report.html"


def write_files(folder: Path, files: dict[str, bytes]) -> None:
    """Write ``{path in folder: content}``: every file to a temporary name unique to this
    process first, then all moved into place (in order), so an error before the moves leaves
    every existing file as it was, and a reader never sees a half-written one.

    Raises
    ------
    vbi.ConfigError
        A file or folder cannot be written (the message names it); folders this call made are
        removed again.
    """
    made: list[Path] = []
    staged: list[tuple[Path, Path]] = []
    target = folder
    done = False
    try:
        for sub in dict.fromkeys((folder / rel).parent for rel in files):
            target = sub
            _make_dirs(sub, made)
        for rel, data in files.items():
            target = folder / rel
            tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
            with open(tmp, "xb") as fh:
                staged.append((tmp, target))
                fh.write(data)
        for tmp, target in staged:
            os.replace(tmp, target)
        done = True
    except OSError as exc:
        raise ConfigError(f"{target}: cannot be written ({exc.strerror or exc}); the report is not "
                          "written") from None
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        if not done:
            for d in reversed(made):
                try:
                    d.rmdir()
                except OSError:
                    pass


def _make_dirs(path: Path, made: list[Path]) -> None:
    try:
        make_dirs(path, made)
    except NotADirectoryError as exc:
        raise ConfigError(f"{exc}: exists and is not a directory; the report goes into a folder") from None


def _inline(text: str) -> str:
    """Escape, then render `code` spans (the only inline markup used)."""
    parts = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


# ---------------------------------------------------------------------------- helpers
def _units(ds: xr.Dataset, name: str) -> str:
    return ds[name].attrs.get("units", "1")


def _show(value: float, units: str) -> str:
    s, u = fg.display(units)
    return f"{value * s:.4g} {u}".strip()


def _group(cfg: dict, name: str) -> dict:
    node = cfg.get(name)
    return node if isinstance(node, dict) else {}


def _profile_description(tr: dict) -> str:
    """One track node (no ``add``) in words."""
    kind = tr.get("type", "smooth")
    if kind == "psd":
        family = {"thesis": "thesis PSD class", "fra": "FRA class", "german": "German high-speed spectrum,",
                  "iso8608": "ISO 8608 road class"}.get(tr.get("family", "thesis"), "class")
        return f"{family} {tr.get('irregularity_class')} irregularities (seed {tr.get('seed')})"
    if kind == "csv":
        return f"the measured profile {tr.get('file')}"
    if kind in ("ramp", "step", "bump"):
        where = ", ".join(f"{k} {tr[k]} m" for k in ("start_x", "end_x", "length", "height") if k in tr)
        return f"a {kind} ({where})"
    return "smooth track" if kind == "smooth" else f"a `{kind}` profile"


def _run_description(cfg: dict) -> str:
    br, veh, tr, so = (_group(cfg, g) for g in ("bridge", "vehicle", "track", "solver"))
    parts = [tr, *[a for a in tr.get("add") or [] if isinstance(a, dict)]]
    track = " plus ".join(_profile_description(p) for p in parts)
    if tr.get("run_in"):
        track += f", {tr['run_in']} m run-in"
    contact = veh.get("contact", "rigid")
    if contact != "rigid":
        track += f", `{contact}` wheel-rail contact"
    damping = f"damping ratio {br.get('damping_ratio')}"
    if br.get("en_damping") not in (None, "none"):
        damping = f"EN 1991-2 damping of a {br['en_damping']} bridge" + \
            (" plus the additional damping" if br.get("en_additional_damping") else "")
    if br.get("damping_model") == "modal":
        damping += ", on every mode"
    return (f"Base run: vehicle `{veh.get('type')}` at {cfg.get('speed_kmh')} km/h on bridge "
            f"`{br.get('name', '?')}` (spans {br.get('spans')} m, {damping}), "
            f"{track}, solver `{so.get('name')}` (Newmark β = {so.get('beta')}, γ = {so.get('gamma')}, "
            f"dt {so.get('dt')}).")


def _spans(cfg: dict, source: Path) -> list[float]:
    spans = _group(cfg, "bridge").get("spans", [25.0])
    try:
        out = [float(s) for s in spans]
    except (TypeError, ValueError):
        out = []
    if not out or not all(math.isfinite(s) and s > 0 for s in out):
        raise ConfigError(f"{source}: its recorded configuration has bridge.spans = {spans!r}, not a list of "
                          "span lengths [m]")
    return out


def resonance_speeds(cfg: dict, v_range: tuple[float, float]) -> list[tuple[str, float]]:
    """Resonance speeds v_i = f1 D / i [km/h] inside ``v_range`` for the vehicle's repeated
    load spacings D (bogie centres and wheelbase of a rail car; first-to-last axle otherwise)."""
    from ..bridge import build_bridge
    from ..vehicles import build_vehicle

    try:
        f1 = float(build_bridge(cfg).freqs[0])
        spacings = build_vehicle(cfg).load_spacings
    except Exception:  # noqa: BLE001 - a report never fails on an annotation
        return []
    return [(f"f1·{sym}/{i}", v) for sym, i, v in analytic_resonances(f1, spacings, *v_range, i_max=5)]


def _checks_section(rep: Report, values: dict[str, np.ndarray], spans: list[float], what: str) -> None:
    rep.h("Engineering checks")
    checks = engineering_checks(values, spans)
    if not checks:
        rep.p(f"None of the checked outputs (peak_midspan_acceleration, peak_body_acceleration, daf) is in "
              f"the {what}.")
        return
    rep.p("Deck accelerations are the EN 1990 A2 values (modes up to max(30 Hz, 1.5 f1, f3)); car-body "
          "accelerations are compared with the comfort levels; the DAF with the EN 1991-2 dynamic factor "
          "Φ₂ of the span, an indicator of whether the static design factor covers the computed amplification. "
          f"The share counts the {what} above each limit.")
    rep.table(CHECK_HEADER, [c.row() for c in checks])


# ---------------------------------------------------------------------------- reading
def _read_study(run_dir: Path) -> tuple[xr.Dataset, dict, dict, object]:
    """The study store of a run dir, in memory, with its study identity, base config and
    verification (:class:`vbi.study.store.VerifyReport`); ConfigError naming the store if it is
    not a readable, complete vbi study store."""
    from ..study import open_study
    from ..study.runner import open_verified
    from ..study.store import verify_store

    store = run_dir / STUDY_STORE
    if not store.is_dir():
        raise ConfigError(f"{store}: not a zarr store (a file, not a directory)")
    if not any(store.iterdir()):
        raise ConfigError(f"{store}: an empty directory, not a zarr store")
    # zarr and xarray warn about foreign stores (no consolidated metadata, another zarr
    # format): the error below says what is wrong, so their warnings count only for a good store
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ds = open_study(run_dir, verify=False)   # structure first: a foreign store is named as such
        except json.JSONDecodeError:
            raise ConfigError(f"{store}: its attribute 'study_config' is not JSON (the identity of a vbi "
                              "study)") from None
        except Exception as exc:  # noqa: BLE001 - zarr raises many kinds of errors on foreign content
            # zarr names a metadata file it cannot find by its bare name (ValueError('.zmetadata'))
            bare = len(exc.args) == 1 and isinstance(exc.args[0], str) and len(exc.args[0].split()) == 1
            why = f"no {exc.args[0]} in it; vbi writes consolidated zarr stores" if bare else _brief(exc)
            raise ConfigError(f"{store}: not a readable zarr store ({why})") from None
        ident, base = _check_study(ds, store)
        verification = verify_store(store)
        ds = open_verified(store, verification)    # then integrity: batches that do not verify read as pending
        try:
            ds = ds.load()
        except Exception as exc:  # noqa: BLE001 - a damaged chunk fails only when it is read
            raise ConfigError(f"{store}: damaged study store: its data cannot be read ({_brief(exc)})") from None
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return ds, ident, base, verification


def unused_samples(ds: xr.Dataset, verification) -> str | None:
    """Which samples a study report leaves out and why (None: every sample is done): those of
    batches that failed verification, failed ones and those not computed yet."""
    status = ds.status.values
    n, done = status.size, int(np.sum(status == 1))
    if done == n:
        return None
    b = verification.batch_size
    untrusted = verification.untrusted()
    bad = sum(min(b, n - s) for s in untrusted)
    failed = int(np.sum(status == -1))
    parts = []
    if bad:
        why = [f"{verification.batches(s)}: " + ", ".join(f"{k} {v}" for k, v in verification.damaged[s].items())
               if s in verification.damaged else f"{verification.batches(s)}: written without its record"
               for s in untrusted[:5]]
        parts.append(f"{bad} in batches that failed verification ({'; '.join(why)}"
                     f"{'; ...' if len(untrusted) > 5 else ''}; rerunning the study recomputes them)")
    if failed:
        parts.append(f"{failed} failed (their errors are in the store's `error`)")
    if n - done - bad - failed > 0:
        parts.append(f"{n - done - bad - failed} not computed yet (pending)")
    return f"Not used: {n - done} of {n} samples: {', '.join(parts)}. The tables and figures use the {done} done ones."


def _check_study(ds: xr.Dataset, store: Path) -> tuple[dict, dict]:
    if "study_config" not in ds.attrs:
        names = ", ".join(map(str, list(ds.variables)[:8])) or "no variables"
        raise ConfigError(f"{store}: not a vbi study store: no attribute 'study_config' (it holds {names})")
    ident = _json_attr(ds, "study_config", store)
    base = _json_attr(ds, "config", store)
    factors, outputs = ident.get("factors"), ident.get("outputs")
    histories = ident.get("histories") or []
    if not (isinstance(factors, list) and all(_is_factor(f) for f in factors)):
        raise ConfigError(f"{store}: its study_config has no valid list of factors (name, key, levels or "
                          "low/high, relative, units)")
    if not (isinstance(outputs, list) and outputs and all(isinstance(o, str) for o in outputs)
            and isinstance(histories, list) and all(isinstance(h, str) for h in histories)):
        raise ConfigError(f"{store}: its study_config has no valid list of outputs and histories")
    absent = [a for a in ("study", "design", "seed", "fingerprint") if a not in ds.attrs]
    if absent:
        raise ConfigError(f"{store}: {_are(absent, 'attribute')} missing: not a complete vbi study store")
    needed = ["status", *(f["name"] for f in factors), *outputs, *histories, *(["time"] if histories else [])]
    missing = [v for v in needed if v not in ds.variables]
    if missing:
        raise ConfigError(f"{store}: {_are(missing)} missing (listed in its study_config): an incomplete or "
                          "damaged study store")
    realizations = ident.get("realizations", 1)
    if not isinstance(realizations, int) or realizations < 1:
        raise ConfigError(f"{store}: its study_config has realizations = {realizations!r}, not an integer >= 1")
    stats = [f"{o}_stats" for o in outputs] if realizations > 1 else []
    missing = [v for v in [*stats, *(["realization", "statistic"] if stats else [])] if v not in ds.variables]
    if missing:
        raise ConfigError(f"{store}: {_are(missing)} missing (a study with {realizations} realizations): an "
                          "incomplete or damaged study store")
    per_run = ("sample", "realization") if realizations > 1 else ("sample",)
    for name, dims in [*((n, ("sample",)) for n in ["status", *(f["name"] for f in factors)]),
                       *((o, per_run) for o in outputs), *((v, ("sample", "statistic")) for v in stats)]:
        if ds[name].dims != dims:
            raise ConfigError(f"{store}: variable {name!r} has dimensions {ds[name].dims}; in this study store it "
                              f"has {dims}")
    for name in ["status", *outputs, *stats]:
        if ds[name].dtype.kind not in "biuf":
            raise ConfigError(f"{store}: variable {name!r} is of type {ds[name].dtype}, not numeric")
    for name in histories:
        if ds[name].dims[:2] != ("sample", "time"):
            raise ConfigError(f"{store}: history {name!r} has dimensions {ds[name].dims}; in a study store "
                              "they start with ('sample', 'time')")
    return ident, base


def _is_factor(f) -> bool:
    if not (isinstance(f, dict) and isinstance(f.get("name"), str) and isinstance(f.get("key"), str)
            and isinstance(f.get("units"), str)):
        return False
    if f.get("levels"):
        return isinstance(f["levels"], list)
    return all(isinstance(f.get(k), (int, float)) and not isinstance(f.get(k), bool) for k in ("low", "high"))


def _json_attr(ds: xr.Dataset, name: str, source: Path) -> dict:
    try:
        value = json.loads(ds.attrs[name])
    except KeyError:
        raise ConfigError(f"{source}: no attribute {name!r}") from None
    except (TypeError, ValueError):
        value = None
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: its attribute {name!r} is not a JSON object")
    return value


def _read_sensitivity(path: Path) -> xr.Dataset:
    try:
        sens = open_netcdf(path, load=True)
    except ResultError as exc:
        raise ConfigError(str(exc)) from None
    groups = {"S1": ("S1", "S1_conf", "ST", "ST_conf"), "mu_star": ("mu_star", "sigma"),
              "S1_convergence": ("S1_convergence", "ST_convergence", "n_runs")}
    present = [k for k in groups if k in sens]
    if not present:
        raise ConfigError(f"{path}: no sensitivity indices (S1 or mu_star) in it")
    for key in present:
        missing = [v for v in groups[key] if v not in sens.variables]
        if missing:
            raise ConfigError(f"{path}: {_are(missing)} missing next to {key!r}: an incomplete sensitivity "
                              "file")
        for v in groups[key]:
            if v != "n_runs" and not {"output", "parameter"} <= set(sens[v].dims):
                raise ConfigError(f"{path}: variable {v!r} has dimensions {sens[v].dims}, not (output, parameter)")
    return sens


def _read_run(path: Path) -> tuple[xr.Dataset, dict]:
    try:
        ds, cfg = open_result(path, load=True)
    except ResultError as exc:
        raise ConfigError(str(exc)) from None
    missing = [v for v in RUN_VARIABLES if v not in ds.variables]
    if missing:
        raise ConfigError(f"{path}: {_are(missing)} missing: not a complete vbi-run result")
    if ds["time"].dims != ("time",) or ds["time"].dtype.kind not in "iuf":
        raise ConfigError(f"{path}: its time coordinate is not a series of times on dimension 'time'")
    return ds, cfg


def _are(names: list[str], what: str = "variable") -> str:
    """``variable 'daf' is`` / ``variables 'a', 'b' are``."""
    listed = ", ".join(repr(n) for n in names)
    return f"{what} {listed} is" if len(names) == 1 else f"{what}s {listed} are"


def _brief(exc: Exception) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


# ---------------------------------------------------------------------------- studies
def study_report(run_dir: Path, out: Path | None = None) -> Report:
    """The report of a ``vbi-study`` run dir (written to ``out``, default the run dir)."""
    ds, ident, base, verification = _read_study(run_dir)
    factors = [f["name"] for f in ident["factors"]]
    outputs = list(ident["outputs"])
    rep = Report(out or run_dir, f"Study {ds.attrs['study']}")
    unused = unused_samples(ds, verification)
    if unused:
        log.warning("%s: the report leaves samples out. %s", run_dir / STUDY_STORE, unused)
    done = ds.status.values == 1
    realizations = int(ident.get("realizations", 1))
    raw = ds
    if realizations > 1:
        # every per-sample section below shows the statistic the indices use
        ds = _per_sample(ds, outputs, ident["statistic"])
    rep.p(ds.attrs.get("description") or "")
    rep.p(f"{ds.attrs['design']} design, {ds.sizes['sample']} samples ({int(done.sum())} done, "
          f"{int((ds.status.values == -1).sum())} failed), seed {ds.attrs['seed']}. {_run_description(base)}")
    if unused:
        rep.p(unused)
    if realizations > 1:
        rep.p(f"Each sample ran on {realizations} realizations of the track irregularities (realization r sets "
              f"every track seed to seed + r; realization 0 is the track as given). The sensitivity indices and "
              f"the per-sample tables and figures use {_statistic_words(ident, realizations)}; the output table "
              f"and the engineering checks count every run ({realizations} per sample).")
    rep.p(f"vbi {ds.attrs.get('vbi_version')} (git {str(ds.attrs.get('git_commit'))[:10]}), store fingerprint "
          f"`{ds.attrs['fingerprint']}`; report by vbi {__version__}. Signs: {ds.attrs.get('sign_convention')}.")
    rep.h("Factors")
    rows = []
    for f in ident["factors"]:
        # in the units column's (display) units: a stiffness level of 5e8 N/m reads 5e+05 kN/m
        scale, unit = fg.display(f["units"])
        shown = lambda v: f"{v * scale:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)  # noqa: E731
        rng = (", ".join(map(shown, f["levels"])) if f["levels"] else
               f"{f['low']:g} … {f['high']:g} × base value" if f["relative"] else
               f"{shown(f['low'])} … {shown(f['high'])}")
        rows.append([f"`{f['name']}`", f"`{f['key']}`", rng, unit or "-",
                     ds[f["name"]].attrs.get("long_name", "")])
    rep.table(["factor", "config key", "range / levels", "units", "description"], rows)
    rep.h("Outputs")
    rows = []
    for o in outputs:
        y = raw[o].values[done]
        u = _units(ds, o)
        stats = ([_show(float(np.nanmin(y)), u), _show(float(np.nanmedian(y)), u), _show(float(np.nanmax(y)), u)]
                 if y.size and np.any(np.isfinite(y)) else ["-"] * 3)
        rows.append([f"`{o}`", fg.display(u)[1] or "-", raw[o].attrs.get("long_name", ""), *stats])
    rep.table(["output", "units", "description", "min", "median", "max"], rows)
    _checks_section(rep, {o: raw[o].values[done].ravel() for o in outputs}, _spans(base, run_dir / STUDY_STORE),
                    "samples" if realizations == 1 else "runs")
    if ds.attrs.get("notes"):
        rep.h("Notes and comparison with the thesis")
        for para in str(ds.attrs["notes"]).strip().split("\n\n"):
            rep.p(" ".join(para.split()))
    sens_path = run_dir / SENSITIVITY
    sens = _read_sensitivity(sens_path) if sens_path.exists() else None
    if sens is not None:
        _sensitivity_section(rep, sens)
    if realizations > 1:
        _realization_section(rep, raw.isel(sample=np.flatnonzero(done)), factors, outputs, sens, realizations)
    if ds.attrs["design"] == "grid":
        keys = {f["key"]: f["name"] for f in ident["factors"]}
        if "vehicle" in keys and "speed_kmh" in keys:
            _envelope_section(rep, ds.isel(sample=np.flatnonzero(done)), keys["vehicle"], keys["speed_kmh"],
                              outputs, base, _spans(base, run_dir / STUDY_STORE))
        _grid_section(rep, ds, factors, outputs, base)
    else:
        rep.h("Outputs against factors")
        n_done = int(done.sum())
        which = "all samples" if n_done <= fg.MAX_SCATTER else \
            f"{fg.MAX_SCATTER} of the {n_done} samples (a fixed random subset)"
        for o in outputs:
            rep.figure(fg.scatter(ds.isel(sample=np.flatnonzero(done)), o, factors), f"scatter_{o}",
                       f"{o} against every factor, {which}")
    if "midspan_displacement_order" in ds and "midspan_displacement" in ds:
        _orders_section(rep, ds.isel(sample=np.flatnonzero(done)), factors)
    if ident.get("histories"):
        _history_section(rep, ds, factors, outputs, ident["histories"], report_dofs(base),
                         " Histories are of realization 0 (the track as given)." if realizations > 1 else "")
    return rep


def _statistic_words(ident: dict, realizations: int) -> str:
    from ..study.runner import statistic_text

    return statistic_text(ident.get("statistic", "mean"), realizations, float(ident.get("quantile", 0.95)))


def _per_sample(ds: xr.Dataset, outputs: list[str], statistic: str) -> xr.Dataset:
    """The study with each output replaced by its statistic over the realizations (on ``sample``)."""
    new = {}
    for o in outputs:
        var = ds[f"{o}_stats"].sel(statistic=statistic, drop=True)
        new[o] = var.assign_attrs(units=ds[o].attrs.get("units", "1"),
                                  long_name=f"{ds[o].attrs.get('long_name', o)} ({statistic} over the realizations)")
    return ds.drop_vars(outputs).assign(new)


def _most_influential(ds: xr.Dataset, sens: xr.Dataset | None, output: str, factors: list[str]) -> str:
    """The factor with the largest total Sobol index or Morris μ* of ``output``; without indices,
    the one whose level (or decile) means of the per-sample mean vary most (correlation ratio)."""
    for key in ("ST", "mu_star"):
        if sens is not None and key in sens and output in sens.output.values:
            v = sens[key].sel(output=output).values
            if np.any(np.isfinite(v)):
                return str(sens.parameter.values[int(np.nanargmax(v))])
    y = ds[f"{output}_stats"].sel(statistic="mean").values
    ok = np.isfinite(y)
    if ok.sum() < 2 or np.var(y[ok]) == 0:
        return factors[0]
    best, score = factors[0], -1.0
    for f in factors:
        x = ds[f].values
        if x.dtype.kind in "fi" and np.unique(x).size > 10:
            x = np.searchsorted(np.quantile(x, np.linspace(0, 1, 11)[1:-1]), x)   # deciles
        groups = [y[ok & (x == g)] for g in np.unique(x[ok])]
        eta = sum(g.size * (g.mean() - y[ok].mean()) ** 2 for g in groups) / (ok.sum() * np.var(y[ok]))
        if eta > score:
            best, score = f, eta
    return best


def _realization_section(rep: Report, ds: xr.Dataset, factors: list[str], outputs: list[str],
                         sens: xr.Dataset | None, realizations: int) -> None:
    """Spread of the outputs over the track realizations (done samples only)."""
    rep.h("Spread over track realizations")
    rep.p(f"Each sample ran on {realizations} track realizations. CV is the coefficient of variation over the "
          "realizations of a sample (standard deviation with ddof = 1 over |mean|); the table gives its median over "
          "the samples. The realization share is the mean within-sample variance over the variance of all runs: "
          "the part of the output's scatter that the track's randomness explains, and that no factor can.")
    rows, against = [], {}
    for o in outputs:
        st = ds[f"{o}_stats"]
        mean, std = st.sel(statistic="mean").values, st.sel(statistic="std").values
        ok = np.isfinite(mean) & np.isfinite(std) & (mean != 0)
        cv = float(np.median(std[ok] / np.abs(mean[ok]))) if ok.any() else math.nan
        runs = ds[o].values[np.isfinite(ds[o].values).all(axis=1)]
        total = float(np.var(runs, ddof=1)) if runs.size > 1 else math.nan
        share = float(np.mean(np.var(runs, axis=1, ddof=1)) / total) if total > 0 else math.nan
        u = _units(ds, o)
        against[o] = _most_influential(ds, sens, o, factors)
        rows.append([f"`{o}`", f"{cv:.3g}", _show(float(np.median(std[np.isfinite(std)])), u)
                     if np.isfinite(std).any() else "-", f"{share:.1%}" if math.isfinite(share) else "-",
                     f"`{against[o]}`"])
    rep.table(["output", "median CV", "median std", "realization share", "most influential factor"], rows)
    if ds.sizes["sample"]:
        rep.figure(fg.realization_spread(ds, outputs, against), "realization_spread",
                   "Per-sample mean over the realizations with ± 1 standard deviation (bars) and the min–max range "
                   "(thin lines), against each output's most influential factor"
                   + (f" ({fg.MAX_SPREAD} samples, a fixed random subset)" if ds.sizes["sample"] > fg.MAX_SPREAD
                      else ""))


def _sensitivity_section(rep: Report, sens: xr.Dataset) -> None:
    rep.h("Sensitivity")
    if sens.attrs.get("statistic_note"):
        rep.p(f"The indices are computed on {sens.attrs['statistic_note']} (`study.statistic = "
              f"{sens.attrs.get('statistic')}`).")
    if "S1" in sens:
        rep.p(f"Sobol indices with {sens.attrs.get('conf_level', 0.95):.0%} bootstrap confidence half-widths "
              "(SALib). S1 is the share of the output variance explained by a factor alone, ST includes all its "
              "interactions; ST − S1 is the interaction part. Indices of discrete factors refer to the level "
              "index sampled on [0, n).")
        rep.figure(fg.sobol_bars(sens), "sobol_indices", "First-order (S1) and total (ST) Sobol indices")
        for o in sens.output.values:
            s = sens.sel(output=o)
            rows = [[f"`{p}`", f"{float(s.S1.sel(parameter=p)):.3f} ± {float(s.S1_conf.sel(parameter=p)):.3f}",
                     f"{float(s.ST.sel(parameter=p)):.3f} ± {float(s.ST_conf.sel(parameter=p)):.3f}"]
                    for p in sens.parameter.values]
            rep.p(f"`{o}`:")
            rep.table(["factor", "S1", "ST"], rows)
        if "S1_convergence" in sens:
            rep.figure(fg.convergence(sens), "sobol_convergence",
                       "Index convergence over nested sample sizes: ST solid, S1 dashed")
    if "mu_star" in sens:
        rep.p("Morris screening: μ* ranks the factors' overall influence, σ their non-linearity and "
              "interactions.")
        rep.figure(fg.morris(sens), "morris", "Morris μ* against σ")
    if sens.attrs.get("skipped_outputs"):
        rep.p(f"Not analysed: {sens.attrs['skipped_outputs']}.")


def _grid_section(rep: Report, ds: xr.Dataset, factors: list[str], outputs: list[str], base: dict) -> None:
    rep.h("Responses against the swept factors")
    for f in factors:
        if ds[f].values.dtype.kind not in "fiU" or len(np.unique(ds[f].values)) < 2:
            continue
        others = [g for g in factors if g != f and len(np.unique(ds[g].values)) > 1]
        res = []
        if f == "speed_kmh":
            v = ds[f].values.astype(float)
            res = resonance_speeds(base, (float(v.min()), float(v.max())))
        caption = f"Peak responses against {f}" + (" (dotted: resonance speeds v = f1·D/i)" if res else "")
        if len(set(fg.combinations(ds, others))) > fg.MAX_LINES:
            caption += f"; the largest, the median and the range over {', '.join(others)}"
        rep.figure(fg.response_vs_factor(ds, f, outputs, others, res), f"response_vs_{f}", caption)
    if ds.sizes["sample"] > MAX_TABLE_ROWS:
        rep.p(f"The {ds.sizes['sample']} samples are too many to list here; `vbi.open_study` reads them all.")
        return
    rows = [[str(i), *(fg._fmt(ds[f].values[i]) for f in factors),
             *(_show(float(ds[o].values[i]), _units(ds, o)) for o in outputs)] for i in range(ds.sizes["sample"])]
    rep.table(["sample", *factors, *outputs], rows)


MAX_TABLE_ROWS = 200     # a grid's per-sample table beyond this is unreadable


def _envelope_section(rep: Report, ds: xr.Dataset, train: str, speed: str, outputs: list[str], base: dict,
                      spans: list[float]) -> None:
    """EN 1991-2 (6.4.6): the envelope over trains and speeds of the deck acceleration, against the
    EN 1990 A2 limits, and of the DAF, against the dynamic factor Phi_2; the governing cases."""
    from ..config import preset

    show = [o for o in ("peak_midspan_acceleration", "daf", "peak_midspan_displacement") if o in outputs]
    if not show:
        return
    rep.h("Envelope over trains and speeds (EN 1991-2, 6.4.6)")
    trains = [str(t) for t in dict.fromkeys(ds[train].values.tolist())]
    speeds, values, resonances = {}, {o: {} for o in show}, {}
    for t in trains:
        sel = ds[train].values.astype(str) == t
        speeds[t] = ds[speed].values[sel].astype(float)
        for o in show:
            values[o][t] = ds[o].values[sel].astype(float)
        cfg = {**base, "vehicle": preset("vehicle", t)}
        v = speeds[t]
        resonances[t] = [vk for sym, vk in resonance_speeds(cfg, (float(v.min()), float(v.max())))
                         if sym.startswith("f1·D/")]
    limits = {"peak_midspan_acceleration": [(f"EN 1990 A2, {n}: {lim:g} m/s²", lim) for n, lim in DECK_LIMITS],
              "daf": [(f"EN 1991-2 Φ₂ = {phi2(spans):.3g}", phi2(spans))]}
    units = {o: _units(ds, o) for o in show}
    rep.figure(fg.envelope(speeds, values, limits, resonances, units), "envelope",
               "Peak responses against speed, one line per train (triangles: the train's resonance speeds "
               "v = f1·D/i; dashed: the limits)")
    rows = []
    for o in show:
        y = ds[o].values.astype(float)
        i = int(np.nanargmax(y))
        where = f"{ds[train].values[i]} at {float(ds[speed].values[i]):.4g} km/h"
        for text, lim in limits.get(o, [("", math.nan)]):
            verdict = "-" if not math.isfinite(lim) else ("pass" if y[i] <= lim else "FAIL")
            rows.append([f"`{o}`", _show(float(y[i]), units[o]), where, text or "-", verdict])
    rep.table(["output", "maximum", "governing train and speed", "limit", "verdict"], rows)
    rows = [[t, *(_show(float(np.nanmax(values[o][t])), units[o]) + " at "
                  f"{float(speeds[t][int(np.nanargmax(values[o][t]))]):.4g} km/h" for o in show)] for t in trains]
    rep.table(["train", *show], rows)


def report_dofs(cfg: dict) -> tuple[str, ...]:
    """The vehicle DOFs whose histories a report shows (the vehicle model says which)."""
    from ..vehicles import build_vehicle

    try:
        return build_vehicle(cfg).report_dofs
    except Exception:  # noqa: BLE001 - a report never fails on a panel choice
        return ()


def _history_section(rep: Report, ds: xr.Dataset, factors: list[str], outputs: list[str],
                     names: list[str], dofs: tuple[str, ...], note: str = "") -> None:
    n = ds.sizes["sample"]
    if n <= MAX_HISTORY_SAMPLES:
        picks = list(range(n))
        how = "every sample"
    else:
        y = ds[outputs[0]].values
        order = np.argsort(np.where(np.isfinite(y), y, -np.inf))
        picks = sorted({int(order[0]), int(order[len(order) // 2]), int(order[-1])})
        how = f"the samples with the smallest, median and largest {outputs[0]}"
    varying = [f for f in factors if len(np.unique(ds[f].values)) > 1]
    labels = {i: ", ".join(f"{f} = {fg._fmt(ds[f].values[i])}" for f in varying) or f"sample {i}" for i in picks}
    t = ds.time.values
    panels = []
    for name in names:
        var = ds[name]
        units = var.attrs.get("units", "1")
        # vehicle displacements are shown from the static position the run starts in
        rel = name in ("body_displacement", "vehicle_displacement")
        title = (lambda n: f"{n}, from static") if rel else (lambda n: n)
        shift = (lambda y: y - y[..., :1]) if rel else (lambda y: y)
        if var.dims == ("sample", "time"):
            panels.append((title(name), units, t, [(labels[i], shift(var.values[i])) for i in picks]))
        elif "wheel" in var.dims:
            panels.append((f"{name} (leading wheel)", units, t, [(labels[i], var.values[i, :, 0]) for i in picks]))
        elif "dof" in var.dims:
            dof_units = ds.dof_units.values if "dof_units" in ds.coords else ["m"] * ds.sizes["dof"]
            for j, dof in enumerate(ds.dof.values):
                if str(dof) in dofs:
                    u = units.split(" or ")[-1 if dof_units[j] == "rad" else 0]
                    short = name.replace("vehicle_", "")
                    panels.append((title(f"{dof} {short}"), u, t,
                                   [(labels[i], shift(var.values[i, :, j])) for i in picks]))
    if panels:
        rep.h("Time histories")
        rep.p(f"Histories of {how}, on the study's common time grid (NaN after a run ends).{note}")
        for k in range(0, len(panels), 6):
            rep.figure(fg.histories(panels[k:k + 6]), f"histories_{k // 6 + 1}", "Time histories: " +
                       ", ".join(p[0] for p in panels[k:k + 6]))


def _orders_section(rep: Report, ds: xr.Dataset, factors: list[str]) -> None:
    """The asymptotic expansion against a reference solver (the thesis's Figure 3-1): every
    sample of solver ``asymptotic`` beside the sample of another solver with the same other
    factors, their orders and the truncation errors."""
    solver = next((f for f in factors if "asymptotic" in map(str, ds[f].values)), None)
    if solver is None:
        return
    others = [f for f in factors if f != solver]
    key = lambda i: tuple(str(ds[f].values[i]) for f in others)  # noqa: E731
    refs = {key(i): i for i in range(ds.sizes["sample"]) if str(ds[solver].values[i]) != "asymptotic"}
    pairs = [(i, refs[key(i)]) for i in range(ds.sizes["sample"])
             if str(ds[solver].values[i]) == "asymptotic" and key(i) in refs]
    if not pairs:
        return
    rep.h("Asymptotic orders against the reference solution")
    t = ds.time.values
    have_acc = "midspan_acceleration_order" in ds and "midspan_acceleration_en" in ds
    rows = []
    for n, (i, j) in enumerate(pairs):
        where = ", ".join(f"{f} = {fg._fmt(ds[f].values[i])}" for f in others) or "the base run"
        ref_name = str(ds[solver].values[j])
        panels = []
        for qty, total, units in (("displacement", "midspan_displacement", "m"),
                                  ("acceleration", "midspan_acceleration_en", "m s-2")):
            if qty == "acceleration" and not have_acc:
                continue
            z = ds[f"midspan_{qty}_order"].values[i]                      # (time, order)
            kept = [k for k in range(z.shape[1]) if np.any(np.isfinite(z[:, k]))]
            ref = ds[total].values[j]
            sums = np.cumsum(z[:, kept], axis=1)          # NaN after the run ends, as the histories
            # the terms differ by orders of magnitude: order 0 beside the reference, the higher
            # terms on their own scale, and the truncation errors
            short = qty[:5] + "."
            panels.append((f"{short}: {ref_name}, order 0", units, t, [(ref_name, ref), ("order 0", z[:, 0])]))
            panels.append((f"{short}: orders 1, 2", units, t, [(f"order {k}", z[:, k]) for k in kept[1:]]))
            panels.append((f"{short}: sum to k − {ref_name}", units, t,
                           [(f"k = {k}", sums[:, n_k] - ref) for n_k, k in enumerate(kept)]))
            peak = float(np.nanmax(np.abs(ref)))
            for n_k, k in enumerate(kept):
                err = float(np.nanmax(np.abs(sums[:, n_k] - ref))) / peak
                rows.append([where, qty, str(k), _show(float(np.nanmax(np.abs(z[:, k]))), units),
                             _show(float(np.nanmax(np.abs(sums[:, n_k]))), units), _show(peak, units),
                             f"{100 * err:.2f} %"])
        rep.figure(fg.panels_with_legends(panels, ncols=3), f"asymptotic_orders_{n + 1}",
                   f"Asymptotic orders at the output point, {where} (displacement above, EN acceleration below): "
                   f"{ref_name} and the order-0 term, the order-1 and order-2 terms, and the error of the sums "
                   "truncated at order 0, 1 and 2")
    rep.p("Error: the largest difference over the run between the truncated sum and the reference history, as a "
          "share of the reference's peak.")
    rep.table(["sample", "quantity", "order k", "peak of term k", "peak of sum to k", "peak of reference",
               "error of sum to k"], rows)


# ---------------------------------------------------------------------------- single runs
def run_report(run_dir: Path, out: Path | None = None) -> Report:
    """The report of a ``vbi-run`` result (``result.nc``; written to ``out``, default the run dir)."""
    source = run_dir / RUN_RESULT
    ds, cfg = _read_run(source)
    a = ds.attrs
    vehicle = a.get("vehicle", _group(cfg, "vehicle").get("type", "?"))
    rep = Report(out or run_dir, f"Run: {vehicle} at {float(ds.speed) * 3.6:g} km/h")
    rep.p(_run_description(cfg))
    step = a.get("time_step")
    step = f"{step:.3g} s" if isinstance(step, (int, float, np.number)) else "?"
    rep.p(f"Time step {step}, {ds.sizes['time']} steps, bridge "
          f"{a.get('bridge_reduction', '?')} ({a.get('bridge_n_dofs', '?')} DOFs, {a.get('bridge_n_elements', '?')} "
          f"elements), EN cut-off {float(ds.en_cutoff_frequency):.3g} Hz; vbi {a.get('vbi_version')}. "
          f"Signs: {a.get('sign_convention')}.")
    rep.h("Results")
    scalars = [n for n in VARIABLES if n in ds and ds[n].ndim == 0]
    rep.table(["quantity", "value", "description"],
              [[f"`{n}`", _show(float(ds[n]), _units(ds, n)), ds[n].attrs.get("long_name", "")] for n in scalars])
    _checks_section(rep, {n: np.atleast_1d(ds[n].values) for n in scalars}, _spans(cfg, source), "run")
    t = ds.time.values
    panels = [("midspan_displacement", "m", t, [("dynamic", ds.midspan_displacement.values),
                                                 ("static", ds.static_midspan_displacement.values)]),
              ("midspan_acceleration_en", "m s-2", t, [("EN cut-off", ds.midspan_acceleration_en.values)])]
    if "body_displacement" in ds and np.any(np.isfinite(ds.body_displacement.values)):
        body = ds.body_displacement.values
        panels.append(("body_displacement, from static", "m", t, [("car body", body - body[0])]))
        if "body_acceleration" in ds:
            panels.append(("body_acceleration", "m s-2", t, [("car body", ds.body_acceleration.values)]))
    dofs = list(ds.dof.values) if "dof" in ds.dims else []
    if "body_pitch" in dofs and "vehicle_displacement" in ds:
        panels.append(("body_pitch", "rad", t, [("car body", ds.vehicle_displacement.sel(dof="body_pitch").values)]))
    if ds.sizes.get("wheel", 0) and "contact_force" in ds:
        panels.append(("contact_force", "N", t, [(f"wheel {w}", ds.contact_force.values[:, w])
                                                  for w in range(ds.sizes["wheel"])]))
    rep.h("Time histories")
    rep.figure(fg.histories(panels), "histories", "Bridge output point and car body: displacements, "
               "accelerations, pitch and contact forces")
    return rep


def build_report(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Write the report of a study or run dir (into ``out``, default the run dir); return the
    path of ``report.html``.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` holds neither ``study.zarr`` nor ``result.nc``.
    vbi.ConfigError
        An input is damaged or not vbi's (the message names the file and what is wrong), or
        ``out`` is not a folder that can be written; no file is changed then.
    """
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else None
    if out is not None and out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a directory; the report goes into a folder")
    if (run_dir / STUDY_STORE).exists():
        rep = study_report(run_dir, out)
    elif (run_dir / RUN_RESULT).exists():
        rep = run_report(run_dir, out)
    else:
        raise FileNotFoundError(f"{run_dir}: neither {STUDY_STORE} nor {RUN_RESULT} is there")
    return rep.write()
