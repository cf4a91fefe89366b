"""The documentation names only paths that exist, the README stays a short front page, and the
docs index lists every document.

Scanned: README.md, docs/*.md, studies/README.md, reports/README.md, examples/README.md. Two
kinds of reference are checked:

- markdown link targets that are relative (not http, https or mailto), without their #anchor,
  resolved against the folder of the document (as GitHub does, through a symbolic link such as
  studies/ without following it);
- inline code spans (`...`) that look like a repository path: no spaces, no "=", no "*", not
  starting with "-", and either ending in a file extension of the repository (.py, .md, .yaml,
  .csv, .nc, .ipynb, .toml) or holding a "/". A span with a "/" and no such extension is taken
  as a path only when it starts with ./ or ../, ends with "/", or its first part is an entry of
  the repository root or of the document's folder: that keeps units (km/h) and ratios (dw/dx)
  out. Such a span is looked up at the repository root, then in the document's folder.
  `pkg://package.name/file` is looked up as package/name/file.

Fenced code blocks (commands and file examples) are not scanned. Not checked: absolute paths,
URLs, paths under outputs/ or multirun/, placeholders ("<", "my_", "path/to", "~", "$"), and
the names in OUTPUT_NAMES, which are files a run writes.
"""
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
README_MAX_LINES = 300

EXTENSIONS = (".py", ".md", ".yaml", ".csv", ".nc", ".ipynb", ".toml")
PLACEHOLDERS = ("<", "my_", "path/to", "~", "$")
RUN_DIRS = ("outputs/", "multirun/")

# Files and folders that a run, a study or a report writes into its run dir: named in the docs,
# never in the repository itself. A path that starts with one of them is not checked either.
OUTPUT_NAMES = {
    "result.nc",          # vbi-run's result, one per run dir
    "sensitivity.nc",     # vbi-study's Sobol or Morris indices
    "collected.nc",       # vbi-collect's stacked multirun
    "study.zarr",         # vbi-study's store (and its .manifest/ records)
    ".manifest",          # the store's integrity records, inside study.zarr
    ".hydra",             # Hydra's copy of a run's configuration
    "report.md",          # vbi-report's outputs, in a run dir or --out
    "report.html",
    "figures",
    "vbi-run.log",        # the logs of vbi-run and vbi-study
    "vbi-study.log",
}


def documents() -> list[Path]:
    docs = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
    docs += [ROOT / d / "README.md" for d in ("studies", "reports", "examples")]
    return docs


def strip_fences(text: str) -> str:
    """The text with fenced code blocks blanked (their lines kept, so line numbers hold)."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            out.append("")
        else:
            out.append("" if fenced else line)
    return "\n".join(out)


LINK = re.compile(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
CODE = re.compile(r"(?<!`)`([^`\n]+)`(?!`)")


def skipped(token: str) -> bool:
    if any(p in token for p in PLACEHOLDERS) or token.startswith(RUN_DIRS):
        return True
    first = re.sub(r"^(\.\.?/)+", "", token).split("/")[0]
    return first in OUTPUT_NAMES


def link_targets(text: str):
    for lineno, line in enumerate(strip_fences(text).splitlines(), 1):
        for target in LINK.findall(line):
            if re.match(r"(https?|mailto):", target) or target.startswith("#"):
                continue
            path = target.split("#")[0]
            if path and not skipped(path):
                yield lineno, path


def code_paths(text: str, folder: Path):
    """(line, token, candidates): each path-like code span and where it may be."""
    for lineno, line in enumerate(strip_fences(text).splitlines(), 1):
        for token in CODE.findall(line):
            token = token.strip()
            if not token or " " in token or "=" in token or "*" in token or token.startswith("-"):
                continue
            if token.startswith("pkg://"):
                package, _, rest = token[len("pkg://"):].partition("/")
                token = "/".join([package.replace(".", "/"), rest])
            elif "://" in token or token.startswith("/") or skipped(token):
                continue
            if not re.fullmatch(r"[\w.\-/]+", token, re.ASCII):
                continue
            has_ext = token.endswith(EXTENSIONS)
            if not has_ext:
                if "/" not in token:
                    continue
                first = token.split("/")[0]
                if not (token.startswith(("./", "../")) or token.endswith("/")
                        or (ROOT / first).exists() or (folder / first).exists()):
                    continue
            yield lineno, token, [ROOT / token, folder / token]


def exists(path: Path) -> bool:
    return Path(os.path.normpath(path)).exists()


def missing_paths(doc: Path, text: str) -> list[str]:
    """Every path `doc` (with contents `text`) names that does not exist, as 'doc:line: path'."""
    folder = doc.parent
    name = doc.relative_to(ROOT) if doc.is_relative_to(ROOT) else doc
    bad = []
    for lineno, target in link_targets(text):
        if not exists(folder / target):
            bad.append(f"{name}:{lineno}: link ({target})")
    for lineno, token, candidates in code_paths(text, folder):
        if not any(exists(c) for c in candidates):
            bad.append(f"{name}:{lineno}: `{token}`")
    return bad


def test_every_named_path_exists():
    bad = []
    for doc in documents():
        bad += missing_paths(doc, doc.read_text(encoding="utf-8"))
    assert not bad, "paths named in the docs that do not exist:\n" + "\n".join(bad)


def test_the_check_catches_a_missing_path(tmp_path):
    doc = tmp_path / "doc.md"
    text = ("See `vbi/no_such_module.py`, [a doc](no-such-doc.md), `docs/no-such-folder/`,\n"
            "but not `km/h`, `result.nc`, `outputs/demo/report.html` or `<run dir>/study.zarr`.\n"
            "```\nvbi-run no/such/file.yaml\n```\n")
    doc.write_text(text)
    bad = missing_paths(doc, text)
    assert len(bad) == 3, bad
    assert all(s in "\n".join(bad) for s in ("no_such_module.py", "no-such-doc.md", "no-such-folder"))


def test_readme_is_short_with_a_two_command_quick_start():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= README_MAX_LINES
    quick = re.search(r"^## Quick start\n(.*?)(?=^## )", text, re.S | re.M)
    assert quick, "README.md has no '## Quick start' section"
    blocks = re.findall(r"^```[^\n]*\n(.*?)^```", quick.group(1), re.S | re.M)
    commands = [ln.strip() for block in blocks for ln in block.splitlines() if ln.strip()]
    assert commands == ["make demo", "make test"]


def test_docs_index_lists_every_doc():
    index = (DOCS / "README.md").read_text(encoding="utf-8")
    listed = {Path(os.path.normpath(DOCS / t.split("#")[0])) for t in LINK.findall(strip_fences(index))}
    unlisted = [p.name for p in sorted(DOCS.glob("*.md")) if p.name != "README.md" and p not in listed]
    assert not unlisted, f"docs/README.md does not list: {unlisted}"
