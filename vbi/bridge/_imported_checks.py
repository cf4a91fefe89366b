"""Checks of an imported FE model's inputs (:mod:`vbi.bridge.imported`): its size before its
files are read, the magnitude of its matrices' entries, and whether its deck table spans it.

Size.  A matrix file's header gives its size (MatrixMarket's size line, a Harwell–Boeing
header, the array headers of ``.npy`` and ``.npz``); the memory of reading and reducing the model
(the files' entries in the sparse formats and their symmetric copies, the sparse factor, the
Lanczos vectors of the eigen-solution) is estimated from it against the run's memory budget
before anything is read: a header that declares 2e9 x 2e9 is refused in milliseconds.

Entries.  Besides being finite and symmetric (:mod:`vbi.bridge._matrix_files`), every entry is bounded
(:data:`MAX_STIFFNESS_ENTRY`, :data:`MAX_MASS_ENTRY`: far beyond any element of a bridge, penalty
constraints and large added masses included); ``M`` has no negative diagonal entry and ``K`` no
diagonal entry <= 0 (each named, with the DOF).

Deck.  The deck table must describe the line the wheels run on over the whole model: its
stations within :data:`~vbi.bounds.MAX_BRIDGE_LENGTH`, some ``w_dof`` unrestrained, and the
deck must see the model's motion.  In the mode that carries most of the deck's static compliance
under a uniform load along it (its fundamental vertical mode: the one the wheels excite most),
no DOF of the model may move more than :data:`DECK_MOTION_RATIO` times the deck's largest
displacement.  A deck that covers a part of the bridge (a table cut short, stations of another
model), or whose ``w_dof`` are not the vertical displacements of the deck line, fails it; the
deck line of a bridge carries its largest vertical motion, and a model's rotations (rad) are
smaller than its displacements (m) in any mode longer than a few metres.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp

from ..bounds import MAX_BRIDGE_LENGTH, check_memory
from ..validate import ConfigError

MAX_STIFFNESS_ENTRY = 1e30   # [N/m, N m/rad] of K and [N s/m ...] of C
MAX_MASS_ENTRY = 1e20        # [kg, kg m^2] of M
DECK_MOTION_RATIO = 2.0
# bytes of memory per stored entry of a sparse file while it is read and made symmetric (the
# reader's coordinates and values, the CSR copy, the mirrored and averaged copies), per entry of
# a dense one, and per DOF of the model (the factor's and CSR pointers, the Lanczos vectors of the
# first eigen-solutions, the modes)
SPARSE_ENTRY_BYTES = 150
DENSE_ENTRY_BYTES = 24
DOF_BYTES = 400
HB_SUFFIXES = (".hb", ".rsa", ".rua", ".hbmat", ".matrix")


def matrix_size(path: Path) -> tuple[int, int, float]:
    """Rows, columns and the memory [bytes] of reading a matrix file, from its header alone;
    ``(0, 0, 0)`` if the header cannot be read or the format is unknown (the reader then says what
    is wrong with the file)."""
    suffix = path.suffix.lower()
    try:
        if suffix == ".mtx":
            rows, cols, entries, fmt, _, symmetry = scipy.io.mminfo(str(path))
            if fmt == "array":
                return rows, cols, DENSE_ENTRY_BYTES * float(rows) * cols
            mirrored = 2.0 if symmetry != "general" else 1.0
            return rows, cols, SPARSE_ENTRY_BYTES * mirrored * entries
        if suffix in HB_SUFFIXES:
            with open(path, encoding="ascii", errors="replace") as f:
                head = [f.readline() for _ in range(3)]
            rows, cols, entries = (int(head[2][i:i + 14]) for i in (14, 28, 42))
            return rows, cols, SPARSE_ENTRY_BYTES * 2.0 * entries
        if suffix == ".npy":
            shape = np.load(path, mmap_mode="r", allow_pickle=False).shape
            return _dense_shape(shape)
        if suffix == ".npz":
            return _npz_size(path)
    except ConfigError:
        raise
    except Exception:  # noqa: BLE001 - a malformed header: read_matrix reports it, reading little
        pass
    return 0, 0, 0.0


def _dense_shape(shape: tuple[int, ...]) -> tuple[int, int, float]:
    if len(shape) != 2:
        raise ConfigError(f"holds an array of shape {shape}, not a matrix")
    return shape[0], shape[1], DENSE_ENTRY_BYTES * float(shape[0]) * shape[1]


def _npz_size(path: Path) -> tuple[int, int, float]:
    """The size of a ``.npz``: scipy.sparse.save_npz's (its ``shape`` member) or one dense array."""
    with zipfile.ZipFile(path) as z:
        members = {Path(i.filename).stem: i for i in z.infolist()}
        if "format" in members and "shape" in members:
            rows, cols = (int(v) for v in np.load(z.open(members["shape"].filename), allow_pickle=False))
            stored = sum(i.file_size for name, i in members.items() if name in ("data", "indices", "row", "col"))
            return rows, cols, SPARSE_ENTRY_BYTES / 12.0 * 2.0 * stored
        if len(members) == 1:
            with z.open(next(iter(members.values())).filename) as f:
                version = np.lib.format.read_magic(f)
                read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
                    np.lib.format.read_array_header_2_0
                shape = read(f)[0]
            return _dense_shape(shape)
    return 0, 0, 0.0              # read_matrix names what is wrong


def check_model_size(paths: dict[str, Path]) -> None:
    """Refuse a model whose files (``{key: path}`` of the matrices) declare a size that the memory
    budget cannot read and reduce, before any file is read."""
    need, sizes = 0.0, {}
    for key, path in paths.items():
        try:
            rows, cols, read = matrix_size(path)
        except ConfigError as exc:
            raise ConfigError(f"bridge.{key} = {str(path)!r}: {exc}") from None
        if rows != cols:
            raise ConfigError(f"bridge.{key} = {str(path)!r}: the matrix is {rows} x {cols}, not square")
        sizes[key] = rows
        need += read
    if not sizes:
        return
    key = max(sizes, key=sizes.get)   # the largest declaration: the file to name
    n = sizes[key]
    need += DOF_BYTES * float(n)
    if n < 2000:                      # a small model is solved densely (all its modes)
        need += 8.0 * 6 * float(n) ** 2
    check_memory(need, f"bridge.{key} = {str(paths[key])!r}: a model of {n} DOFs (from the header of the file)",
                 "export a coarser model (or only the part of it the deck's modes need)")


def check_entries(A: sp.csr_matrix, name: str) -> None:
    """Refuse entries of a matrix beyond their bound, a negative diagonal entry of ``M`` and a
    diagonal entry <= 0 of ``K`` (``name``: M, K or C; the caller adds the key and the file)."""
    bound = MAX_MASS_ENTRY if name == "M" else MAX_STIFFNESS_ENTRY
    if A.nnz and not np.max(np.abs(A.data)) <= bound:
        coo = A.tocoo()
        i = int(np.argmax(np.abs(coo.data)))
        r, c = coo.row[i], coo.col[i]
        raise ConfigError(f"{name}[{r}, {c}] = {coo.data[i]:.4g}: entries must be within +-{bound:g} (in N, m, kg: far "
                          "beyond any element of a bridge, penalty constraints and added masses included); check the "
                          "units of the export")
    d = A.diagonal()
    bad = np.flatnonzero(d < 0) if name == "M" else np.flatnonzero(d <= 0) if name == "K" else np.zeros(0, int)
    if bad.size:
        i = int(bad[0])
        what = ("a mass matrix's diagonal entries are the masses and inertias of its DOFs, >= 0" if name == "M" else
                "every DOF of a supported model has a stiffness > 0: a DOF the supports remove must be left out of "
                "the export (or kept as a unit diagonal with zero mass)")
        raise ConfigError(f"is not positive definite: {name}[{i}, {i}] = {d[i]:.4g} ({int(bad.size)} such diagonal "
                          f"entries; 0-based): {what}")


def check_deck_length(x: np.ndarray) -> None:
    """Refuse deck stations spanning more than :data:`~vbi.bounds.MAX_BRIDGE_LENGTH`."""
    if not x[-1] - x[0] <= MAX_BRIDGE_LENGTH:
        raise ConfigError(f"the deck runs from x = {x[0]:g} to {x[-1]:g} m, more than {MAX_BRIDGE_LENGTH:g} m; are the "
                          "stations in m?")


def check_deck_spans(deck, w2: np.ndarray, phi: np.ndarray) -> None:
    """Refuse a deck table that does not span the model (module notes), from the model's lowest
    modes ``phi`` (n_dofs, k), mass-normalised, with eigenvalues ``w2`` [rad^2/s^2]; ``deck`` is
    the :class:`~vbi.bridge.imported.DeckLine` (the caller adds the key and the file)."""
    w = deck.dofs[::2] if deck.rotations else deck.dofs
    on = w >= 0                           # some: read_deck_table refuses a deck restrained everywhere
    # a uniform unit load along the deck: each node's tributary length
    x = deck.node_x
    trib = np.diff(np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]]))
    load = np.zeros(phi.shape[0])
    load[w[on]] = trib[on]
    gamma = load @ phi
    j = int(np.argmax(gamma**2 / np.maximum(w2, np.finfo(float).tiny)))
    rotations = deck.dofs[1::2] if deck.rotations else np.zeros(0, dtype=np.int64)
    moving = np.ones(phi.shape[0], dtype=bool)
    moving[rotations[rotations >= 0]] = False             # the deck's named rotations are in rad
    mode = np.abs(phi[:, j])
    deck_peak = float(np.max(mode[w[on]]))
    dof = int(np.flatnonzero(moving)[np.argmax(mode[moving])])
    if mode[dof] > DECK_MOTION_RATIO * deck_peak:
        ratio = mode[dof] / deck_peak if deck_peak > 0 else np.inf
        f = np.sqrt(max(w2[j], 0.0)) / (2 * np.pi)
        raise ConfigError(f"the deck does not span the model: in mode {j + 1} ({f:.4g} Hz), the one a load along the "
                          f"deck excites most, DOF {dof} of the matrices moves {ratio:.3g} times as much as any deck "
                          f"node (more than {DECK_MOTION_RATIO:g}); the deck (x = {deck.x0:g} to "
                          f"{deck.x0 + deck.length:g} m, {int(on.sum())} vertical DOFs of {phi.shape[0]}) must list "
                          "the deck nodes from the bridge's entrance to its exit, with w_dof their vertical "
                          "displacements (docs/imported-models.md)")
