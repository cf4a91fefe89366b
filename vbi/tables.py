"""Numeric columns of a comma-separated text file, checked line by line (measured track
profiles, axle lists).

Blank lines and lines starting with ``#`` are skipped; the first other line is the header, which
names the wanted columns (case-insensitive, each once; other columns are ignored); every data
line has as many fields as the header, and every wanted field is a finite number.  Errors are
:class:`~vbi.validate.ConfigError` naming the line; the caller adds the key and the file.
"""
from __future__ import annotations

import importlib.util
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path, PurePosixPath

from .bounds import check_table_size
from .validate import ConfigError


def data_file(file: str, key: str) -> Path:
    """The existing file a configuration key names: ``pkg://<package>/<path>`` inside an
    installed package, else a path relative to the current directory; ConfigError naming ``key``
    if there is no such file (or package), or if a package path leaves its package."""
    if not isinstance(file, str) or not file:
        raise ConfigError(f"{key} = {file!r}: must be the path of a file")
    if file.startswith("pkg://"):
        path = _package_file(file, key)
    else:
        path = Path(file).expanduser().absolute()
    if not path.is_file():
        raise ConfigError(f"{key} = {file!r}: no such file ({path}; a relative path is relative to the current "
                          "directory)")
    return path


_PACKAGE = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")


def _package_file(file: str, key: str) -> Path:
    """The path of ``pkg://<package>/<inner>``: inside the package's directory (``inner`` is
    relative and has no ``..``), found without running the package's code."""
    package, _, inner = file[len("pkg://"):].partition("/")
    form = ("a package file is named pkg://<package>/<path inside it> (e.g. "
            "pkg://vbi.bridge/data/thesis_25m_deck.csv)")
    parts = PurePosixPath(inner).parts
    if not _PACKAGE.fullmatch(package) or not parts or inner.startswith("/") or "\\" in inner or ".." in parts:
        raise ConfigError(f"{key} = {file!r}: {form}, the path relative and without '..'")
    root = _package_dir(package)
    if isinstance(root, str):
        raise ConfigError(f"{key} = {file!r}: {root}; {form}")
    return root.joinpath(*parts)


@lru_cache(maxsize=64)
def _package_dir(package: str) -> Path | str:
    """The directory of an installed package, or why there is none: a top-level package is
    located, not imported (a dotted name imports its parents)."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError) as exc:
        return f"no such package ({exc})"
    places = list(spec.submodule_search_locations or []) if spec is not None else []
    if not places:
        return "no such package" if spec is None else f"{package} is a module, not a package"
    return Path(places[0])


@dataclass(frozen=True)
class Columns:
    """The wanted columns of a file, the line number of each data row, the file's line count and
    whether it had a header line at all."""

    values: dict[str, list[float]]
    lines: list[int]
    n_lines: int
    has_header: bool = False


def check_increasing_x(row: list[float], texts: list[str], n: int, so_far: Columns, rule: str) -> None:
    """Refuse a line whose ``x`` (the first column) is not above the previous line's; ``rule`` says
    what the file must do instead."""
    xs = so_far.values["x"]
    if xs and row[0] <= xs[-1]:
        what = "repeats" if row[0] == xs[-1] else "is below"
        raise ConfigError(f"line {n}: x = {texts[0]} {what} x = {xs[-1]!r} of line {so_far.lines[-1]}; {rule}")


def read_columns(path: Path, names: tuple[str, ...], all_unique: bool = False,
                 check_row: Callable[[list[float], list[str], int, Columns], None] | None = None,
                 max_rows: int | None = None, rows_are: str = "data lines") -> Columns:
    """The columns ``names`` of the file at ``path``.

    ``all_unique``: every header field must differ, not only the wanted ones.  ``check_row(row,
    texts, line, so_far)`` is called for each data row as it is read (its values, their texts),
    before the row is added, so a check across rows reports the first offending line.
    ``max_rows``: refuse a file with more data rows (``rows_are``: what a row is, for the
    message).  A file over :data:`~vbi.bounds.MAX_TABLE_BYTES` is refused before it is read, and
    the text of a first line that is not a CSV header is not repeated (it may be any file's).
    """
    try:
        check_table_size(Path(path).stat().st_size)
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()   # -sig: a spreadsheet's BOM
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read the file ({exc})") from None
    out = Columns({c: [] for c in names}, [], len(lines))
    header = None
    for n, line in enumerate(lines, 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f.strip() for f in text.split(",")]
        if header is None:
            header = [f.lower() for f in fields]
            if any(header.count(c) != 1 for c in names) or (all_unique and len(set(header)) < len(header)):
                wanted = " and ".join(names)
                if not (_HEADER_TEXT.fullmatch(text) and any(c in text for c in ",;\t")):
                    raise ConfigError(f"line {n}: the file is not a CSV table with the columns {wanted} (its first "
                                      "line that is not blank or a # comment must be a comma-separated header "
                                      f"naming them, e.g. {','.join(names)})")
                raise ConfigError(f"line {n}: the header {text!r} must name the columns {wanted}, each "
                                  "once (comma-separated; other columns are ignored)")
            index = [header.index(c) for c in names]
            continue
        if len(fields) != len(header):
            raise ConfigError(f"line {n}: {len(fields)} fields, the header has {len(header)}")
        if max_rows is not None and len(out.lines) >= max_rows:
            raise ConfigError(f"line {n}: more than {max_rows} {rows_are}, the most a file may list")
        row, texts = [], [fields[i] for i in index]
        for c, i in zip(names, index):
            try:
                v = float(fields[i])
            except ValueError:
                raise ConfigError(f"line {n}: {c} = {_short(fields[i])!r} is not a number") from None
            if not math.isfinite(v):
                raise ConfigError(f"line {n}: {c} = {fields[i]!r} is not a finite number")
            row.append(v)
        if check_row is not None:
            check_row(row, texts, n, out)
        for c, v in zip(names, row):
            out.values[c].append(v)
        out.lines.append(n)
    return Columns(out.values, out.lines, out.n_lines, header is not None)


# a first line that may be a table's header (names separated by commas, or by the semicolons or
# tabs of a spreadsheet's export), whose text the message repeats; a line of some other file
# (a configuration, a password file, a single word) is not repeated
_HEADER_TEXT = re.compile(r"[\w .,;\t()\[\]/%*^+-]{1,120}")


def _short(text: str, n: int = 24) -> str:
    """A field's text for a message, cut to ``n`` characters."""
    return text if len(text) <= n else text[:n] + "..."
