"""The generalized plant: built from its blocks (:func:`partitioned_plant`) and split back
into them with every input check (:func:`partition`).

The generalized plant ``P`` has inputs ``[w; u]`` and outputs ``[z; y]``::

    xdot = A x  + B1 w  + B2 u
    z    = C1 x + D11 w + D12 u
    y    = C2 x + D21 w + D22 u

(python-control's ``hinfsyn`` layout: the last ``ncon`` inputs and the last ``nmeas``
outputs are the control channels).  Everything here is bad input when it fails, so it
raises :class:`~cdhr_design.errors.InputError`.
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np

from ...errors import InputError

__all__ = ["NPZ_BLOCKS", "PlantParts", "as_matrix", "partition", "partitioned_plant",
           "read_plant_npz"]


class PlantParts(NamedTuple):
    """The blocks of a generalized plant (a tuple: ``parts[:8]`` drops ``D22``)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray


def as_matrix(x, name: str, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """``x`` as a 2-D float array with the expected shape (``None``: any), finite.

    Raises
    ------
    InputError
        Not a matrix, the wrong shape, or non-finite entries (the message names ``name``).
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim != 2:
        raise InputError(f"{name} must be a matrix, got an array of shape {a.shape}")
    if a.size == 0:
        a = a.reshape(rows if rows is not None else a.shape[0],
                      cols if cols is not None else a.shape[1])
    if (rows is not None and a.shape[0] != rows) or (cols is not None and a.shape[1] != cols):
        raise InputError(
            f"{name} has shape {a.shape}, expected ({rows if rows is not None else '*'}, "
            f"{cols if cols is not None else '*'})"
        )
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has non-finite entries")
    return a


def partitioned_plant(A, B1, B2, C1, C2, D11, D12, D21, D22=None) -> control.StateSpace:
    """Assemble the generalized plant with inputs ``[w; u]`` and outputs ``[z; y]``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix, 1/s.
    B1, B2 : array_like, shape (n, nw), (n, nu)
        Disturbance and control input matrices (units of the channels).
    C1, C2 : array_like, shape (nz, n), (ny, n)
        Performance and measurement output matrices.
    D11, D12, D21 : array_like, shapes (nz, nw), (nz, nu), (ny, nw)
        Feedthrough matrices.
    D22 : array_like, shape (ny, nu), optional
        Feedthrough from ``u`` to ``y``; zero if omitted.

    Returns
    -------
    control.StateSpace
        ``P`` with ``B = [B1 B2]``, ``C = [C1; C2]``, ``D = [[D11, D12], [D21, D22]]``.

    Raises
    ------
    InputError
        If the block dimensions are inconsistent or an entry is not finite.

    Examples
    --------
    >>> P = partitioned_plant([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]], [[0.0]],
    ...                       [[1.0]], [[1.0]])
    >>> P.ninputs, P.noutputs
    (2, 2)
    """
    A = as_matrix(A, "A")
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"A must be square, got shape {A.shape}")
    B1, B2 = as_matrix(B1, "B1", rows=n), as_matrix(B2, "B2", rows=n)
    C1, C2 = as_matrix(C1, "C1", cols=n), as_matrix(C2, "C2", cols=n)
    nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
    D11 = as_matrix(D11, "D11", rows=nz, cols=nw)
    D12 = as_matrix(D12, "D12", rows=nz, cols=nu)
    D21 = as_matrix(D21, "D21", rows=ny, cols=nw)
    D22 = np.zeros((ny, nu)) if D22 is None else as_matrix(D22, "D22", rows=ny, cols=nu)
    return control.ss(
        A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]])
    )


def partition(plant, nmeas: int, ncon: int) -> PlantParts:
    """Split a generalized plant into ``A, B1, B2, C1, C2, D11, D12, D21, D22``.

    Parameters
    ----------
    plant : control.StateSpace or anything ``control.ss`` takes
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements ``y`` (the last outputs) and of controls ``u`` (the last
        inputs), each at least 1 and leaving at least one ``z`` and one ``w``.

    Returns
    -------
    PlantParts

    Raises
    ------
    InputError
        Not a continuous-time state-space system, no states, bad channel counts or
        non-finite matrices.
    """
    if not isinstance(plant, control.StateSpace):
        try:
            plant = control.ss(plant)
        except Exception as err:  # noqa: BLE001 - any conversion failure is bad input
            raise InputError(f"plant is not a state-space system: {err}") from err
    if not plant.isctime():
        raise InputError("only continuous-time plants are supported (plant.dt != 0)")
    for name, val in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or val < 1:
            raise InputError(f"{name} must be a positive integer, got {val!r}")
    A = np.asarray(plant.A, dtype=float)
    B = np.asarray(plant.B, dtype=float)
    C = np.asarray(plant.C, dtype=float)
    D = np.asarray(plant.D, dtype=float)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if ncon >= m:
        raise InputError(
            f"ncon = {ncon} but the plant has {m} inputs: need ncon < ninputs (at least one "
            "disturbance input w)"
        )
    if nmeas >= p:
        raise InputError(
            f"nmeas = {nmeas} but the plant has {p} outputs: need nmeas < noutputs (at least "
            "one performance output z)"
        )
    if n == 0:
        raise InputError("the plant has no states; full-order synthesis needs n >= 1")
    for name, mtx in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(mtx)):
            raise InputError(f"plant matrix {name} has non-finite entries")
    nw, nz = m - ncon, p - nmeas
    return PlantParts(A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:],
                      D[nz:, :nw], D[nz:, nw:])


#: keys of a partitioned plant file (B, C and D22 may stand for B2, C2 and 0)
NPZ_BLOCKS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


def read_plant_npz(path, nmeas: int = 1, ncon: int = 1) -> control.StateSpace:
    """The generalized plant stored in an ``.npz`` file, for ``cdhr synth hinf``.

    Two layouts are read: the partitioned blocks ``A, B1, B2, C1, C2, D11, D12, D21``
    (``D22`` optional; ``B``/``C`` accepted for ``B2``/``C2``), or python-control's
    ``A, B, C, D`` of the whole plant, whose last ``nmeas`` outputs are the measurements
    and last ``ncon`` inputs the controls (the ``hinfsyn`` convention).

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file (``numpy.savez``); no pickled objects are loaded.
    nmeas, ncon : int
        Measurement and control channel counts (used for the ``A, B, C, D`` layout and
        checked against the blocks otherwise).

    Returns
    -------
    control.StateSpace
        The plant with inputs ``[w; u]`` and outputs ``[z; y]``.

    Raises
    ------
    InputError
        One line naming the file and the key: not an ``.npz`` archive (an ``.npy``, a
        truncated file), a missing block, an array that is not real and numeric (strings,
        objects, complex numbers), a non-finite entry, inconsistent sizes.
    """
    import zipfile
    from pathlib import Path

    p = Path(path)
    try:
        data = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{p}: cannot read as .npz: {exc}") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise InputError(f"{p}: a single array (.npy), expected an .npz archive of the "
                         f"plant's matrices ({', '.join(NPZ_BLOCKS[:-1])} or A, B, C, D)")
    with data:
        arrays = {}
        for key in data.files:
            try:
                arr = data[key]
            except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
                raise InputError(f"{p}: key {key}: cannot read: {exc}") from None
            if arr.dtype.kind not in "biuf":
                what = "complex" if arr.dtype.kind == "c" else f"of dtype {arr.dtype}"
                raise InputError(f"{p}: key {key}: {what}; expected a real numeric matrix")
            if not np.all(np.isfinite(arr)):
                raise InputError(f"{p}: key {key}: expected finite numbers")
            arrays[key] = np.atleast_2d(np.asarray(arr, dtype=float))
    keys = set(arrays)
    if {"A", "B", "C", "D"} <= keys and not keys & {"B1", "C1", "D11"}:
        a, b, c, d = (arrays[k] for k in "ABCD")
        if b.ndim != 2 or c.ndim != 2 or d.shape != (c.shape[0], b.shape[1]):
            raise InputError(f"{p}: A {a.shape}, B {b.shape}, C {c.shape}, D {d.shape} do "
                             "not form a state-space system")
        if not (0 < ncon < b.shape[1] and 0 < nmeas < c.shape[0]):
            raise InputError(f"{p}: --ncon {ncon} of {b.shape[1]} inputs and --nmeas "
                             f"{nmeas} of {c.shape[0]} outputs: each must leave at least "
                             "one exogenous channel")
        nw, nz = b.shape[1] - ncon, c.shape[0] - nmeas
        return partitioned_plant(a, b[:, :nw], b[:, nw:], c[:nz], c[nz:], d[:nz, :nw],
                                 d[:nz, nw:], d[nz:, :nw], d[nz:, nw:])

    def get(*names, required=True):
        for n in names:
            if n in arrays:
                return arrays[n]
        if required:
            raise InputError(f"{p}: key {' or '.join(names)} missing (has "
                             f"{', '.join(sorted(keys))}; or give A, B, C, D with --nmeas "
                             "and --ncon)")
        return None

    plant = partitioned_plant(get("A"), get("B1"), get("B2", "B"), get("C1"), get("C2", "C"),
                              get("D11"), get("D12"), get("D21"), get("D22", required=False))
    nu, ny = get("B2", "B").shape[1], get("C2", "C").shape[0]
    if (nu, ny) != (ncon, nmeas):
        raise InputError(f"{p}: the blocks give {nu} control input(s) and {ny} "
                         f"measurement(s); --ncon {ncon} and --nmeas {nmeas} disagree")
    return plant
