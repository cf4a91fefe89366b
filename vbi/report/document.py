"""The report document: a list of blocks (headings, paragraphs, tables, figures) rendered twice,
as ``report.md`` and as a self-contained ``report.html`` (figures embedded as base64 PNG), so the
two always say the same thing; and the writing of it with its ``figures/*.png|svg``.

Every output file is written to a temporary name next to it and moved into place at the end, so
a report that fails leaves an earlier one as it was.
"""
from __future__ import annotations

import base64
import html
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

from ..rundir import make_dirs
from ..validate import ConfigError
from . import figures as fg

FIGURES = "figures"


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
