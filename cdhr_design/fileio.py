"""Atomic file writes: a failed write never leaves a half-written file behind.

Every output file of the package goes through :func:`atomic_write` (or its one-file
forms :func:`atomic_write_text`, :func:`atomic_write_bytes`): the content is written to a
temporary sibling of the target, then renamed into place. A new file gets the
permissions a user expects, ``0o666 & ~umask`` (0644 under the usual umask 022), because
the temporary file is created with mode 0o666 and the kernel applies the umask (and any
default ACL of the folder); a file that already exists keeps its permission bits.
"""

from __future__ import annotations

import contextvars
import os
import secrets
import stat
from collections.abc import Mapping
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

__all__ = ["FIGURE_SUFFIXES", "atomic_write", "atomic_write_bytes", "atomic_write_text",
           "check_output", "new_directory", "read_text", "staged_outputs"]

#: file types a figure can be written as (what matplotlib's Agg, PDF and SVG backends write)
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def read_text(path: str | Path, error: type[Exception] = InputError,
              what: str = "text") -> str:
    """The contents of a text file decoded as UTF-8 (a UTF-8 byte-order mark accepted).

    Every text input of the package (parameter files, scenarios, pulley specs, logs,
    controller files, pose lists) is read through here, so a file in another encoding
    or a binary file is refused the same way everywhere: one line naming the file, the
    first offending byte and its offset.

    Raises
    ------
    error
        ``"{path}: cannot read: ..."`` or ``"{path}: not UTF-8 {what}: byte 0x.. at
        offset N (save the file as UTF-8)"``.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        bad = raw[exc.start:exc.start + 1]
        raise error(f"{p}: not UTF-8 {what}: byte 0x{bad.hex()} at offset {exc.start} "
                    "(save the file as UTF-8)") from None
    if "\x00" in text:
        raise error(f"{p}: not UTF-8 {what}: a NUL byte at offset {text.index(chr(0))} "
                    "(a binary file?)")
    return text


def check_output(path: str | Path, flag: str, *, kind: str = "file",
                 suffixes: tuple[str, ...] = ()) -> Path:
    """Check an output target before any work is done, so that a command fails at once
    (one line naming the flag and the path) instead of after minutes, and never with a
    partial set of outputs.

    Parameters
    ----------
    path : str or Path
        The target given on the command line.
    flag : str
        The option it came from (``"--json"``), for the message.
    kind : {"file", "dir"}
        ``"file"``: a file to be written or replaced; its folder must exist and be
        writable, and the path must not be a directory. ``"dir"``: a folder files are
        written into; it may exist (as a writable directory) or be created in an existing
        writable folder.
    suffixes : tuple of str
        Accepted file suffixes (lower case, with the dot), empty for any.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        ``"--json out/x.json: folder out does not exist"`` and the like.
    """
    if kind not in ("file", "dir"):
        raise InputError(f"check_output: kind must be 'file' or 'dir', got {kind!r}")
    p = Path(path)
    where = f"{flag} {path}"
    if str(path).strip() == "":
        raise InputError(f"{flag}: expected a path, got an empty string")
    if kind == "file":
        if p.is_dir():
            raise InputError(f"{where}: is a directory; expected a file name")
        if suffixes and p.suffix.lower() not in suffixes:
            raise InputError(f"{where}: expected a file ending in {', '.join(suffixes)}")
        if p.exists() and not os.access(p, os.W_OK):
            raise InputError(f"{where}: the file exists and is not writable")
        folder = p.parent
    else:
        if p.exists() and not p.is_dir():
            raise InputError(f"{where}: is a file; expected a directory")
        folder = p if p.is_dir() else p.parent
    folder = folder if str(folder) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{where}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{where}: folder {folder} is not writable")
    return p


def atomic_write(files: Mapping[str | Path, str | bytes], *, encoding: str = "utf-8"
                 ) -> tuple[Path, ...]:
    """Write several files all-or-nothing.

    Every file is first written completely to a temporary sibling; only when all are
    written are they renamed into place, in the given order. If any write fails, the
    temporary files are removed and no target is touched.

    Parameters
    ----------
    files : mapping of str or Path to str or bytes
        Target path -> content; ``str`` content is encoded with ``encoding``. Missing
        parent folders are created.
    encoding : str
        Text encoding of ``str`` contents.

    Returns
    -------
    tuple of Path
        The targets, in the given order.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> [p.name for p in atomic_write({d / "a.txt": "one", d / "b.bin": b"two"})]
    ['a.txt', 'b.bin']
    """
    targets = [(Path(p), data.encode(encoding) if isinstance(data, str) else bytes(data))
               for p, data in files.items()]
    stage = _STAGE.get()
    if stage is not None:                       # inside staged_outputs(): held until its end
        for path, data in targets:
            stage[path.absolute()] = data
        return tuple(p for p, _ in targets)
    temps: list[tuple[Path, Path]] = []
    try:
        for path, data in targets:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = _write_temp(path, data)
            temps.append((tmp, path))
        for tmp, path in temps:
            os.replace(tmp, path)
        temps = []
    finally:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
    return tuple(p for p, _ in targets)


#: the files held by the innermost :func:`staged_outputs` (None outside one)
_STAGE: contextvars.ContextVar[dict[Path, bytes] | None] = contextvars.ContextVar(
    "cdhr_staged_outputs", default=None)


@contextmanager
def staged_outputs():
    """Hold every write of :func:`atomic_write` (and so of every output of the package:
    JSON, CSV, TOML, STL, DXF, figures) until the block ends, then write them all
    together, all or nothing. If the block raises -- a failed step, a refused input,
    Ctrl-C -- nothing is written, so a command never leaves a partial set of outputs or
    replaces an earlier good file before it fails. The CLI runs each command inside one.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with staged_outputs():
    ...     _ = atomic_write_text(d / "a.txt", "one")
    ...     (d / "a.txt").exists()
    False
    >>> (d / "a.txt").read_text()
    'one'
    """
    files: dict[Path, bytes] = {}
    token = _STAGE.set(files)
    try:
        yield files
    finally:
        _STAGE.reset(token)
    if files:
        atomic_write(files)


def atomic_write_text(path: str | Path, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`).

    Parameters
    ----------
    path : str or Path
        Target file.
    text : str
        Content.
    encoding : str
        Text encoding.

    Returns
    -------
    Path
        The target.
    """
    return atomic_write({path: text}, encoding=encoding)[0]


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`).

    Parameters
    ----------
    path : str or Path
        Target file.
    data : bytes
        Content.

    Returns
    -------
    Path
        The target.
    """
    return atomic_write({path: data})[0]


def new_directory(parent: str | Path, prefix: str) -> Path:
    """Create a fresh, uniquely named directory in ``parent`` with the permissions of a
    new directory, ``0o777 & ~umask`` (unlike :func:`tempfile.mkdtemp`, which makes it
    0700): a directory built there and renamed into place looks like one made by hand.

    Parameters
    ----------
    parent : str or Path
        Existing folder.
    prefix : str
        Start of the directory's name.

    Returns
    -------
    Path
        The new, empty directory.
    """
    for _ in range(100):
        path = Path(parent) / f"{prefix}{secrets.token_hex(4)}"
        try:
            path.mkdir(mode=0o777)
        except FileExistsError:
            continue
        return path
    raise FileExistsError(f"{parent}: no free name for a directory {prefix}*")


def _write_temp(path: Path, data: bytes) -> Path:
    """Write ``data`` to a new temporary sibling of ``path``; return its path."""
    try:
        keep = stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        keep = None
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            # mode 0o666: the kernel applies the umask, as for any new file
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        break
    else:
        raise FileExistsError(f"{path}: no free name for a temporary file")
    try:
        with os.fdopen(fd, "wb") as fh:
            if keep is not None:
                os.fchmod(fh.fileno(), keep)
            fh.write(data)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp
