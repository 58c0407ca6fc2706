"""Results of long computations kept between runs (the report's sections).

A second ``cdhr report`` on the same robot with nothing changed should not redo minutes of
synthesis, validation and planning.  A result is stored under the SHA-256 of

- the computation's name and its *key parts*: the inputs that determine it (a parameter
  set, the quick-form flag, a sample count) and the keys of the results it takes from
  other computations (so a changed inner-loop design invalidates the validation that used
  it, without pickling the design itself);
- the package's source: every ``.py`` and data file under ``cdhr_design`` (hashed once
  per process), so any code change invalidates every result;
- the Python version and the versions of the numerical dependencies (a solver's release
  may change an answer).

Values are pickled into ``<cache>/results/<name>-<key>.pkl`` (the cache directory of
:mod:`cdhr_design.compile_cache`), written to a temporary file and renamed, so a crash
never leaves a partial entry; an entry that cannot be read is recomputed and replaced.
The newest :data:`KEEP` entries of each computation are kept.  Files drawn from a
result (the report's figures) can be kept beside it under the result's key
(:func:`store_files`, ``<cache>/files/<name>-<key>/``) and reused when the result itself
came from the cache.  ``CDHR_RESULT_CACHE=0``
turns the cache off; ``cdhr cache clear`` empties it with the compiled libraries.  Only
the user's own cache directory is read (the same trust as the compiled libraries loaded
from it).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import casadi as ca

from .compile_cache import cache_dir

__all__ = ["ResultCacheInfo", "cached", "clear_results", "enabled", "result_cache_info",
           "result_key", "source_fingerprint", "store_files", "stored_files"]

_DIR = "results"
_SUFFIX = ".pkl"
#: entries kept per computation name (the newest; older ones are from earlier sources
#: or other parameter sets)
KEEP = 8
#: the distributions whose release is part of every key
_DEPENDENCIES = ("casadi", "numpy", "scipy", "control", "slycot", "cvxpy", "clarabel",
                 "matplotlib", "trimesh", "manifold3d")


@dataclass(frozen=True)
class ResultCacheInfo:
    """The result cache: its directory, the number of entries and their size [bytes]."""

    path: Path
    entries: int
    size_bytes: int

    def __str__(self) -> str:
        return (f"{self.path}: {self.entries} cached result"
                f"{'' if self.entries == 1 else 's'}, {self.size_bytes / 1e6:.1f} MB")


def enabled() -> bool:
    """False when ``$CDHR_RESULT_CACHE`` is ``0``, ``off``, ``no`` or ``false``."""
    return os.environ.get("CDHR_RESULT_CACHE", "1").strip().lower() not in (
        "0", "off", "no", "false")


@lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 of the package's files (``.py``, ``.toml``; path and content), the Python
    version and the dependencies' versions: a change to any invalidates every result."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256(sys.version.encode())
    for dist in _DEPENDENCIES:
        try:
            version = metadata.version(dist)
        except metadata.PackageNotFoundError:
            version = "-"
        h.update(f"\0{dist}={version}".encode())
    for path in sorted(p for ext in ("*.py", "*.toml") for p in root.rglob(ext)):
        h.update(b"\0" + str(path.relative_to(root)).encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def result_key(name: str, key_parts: tuple) -> str:
    """The key of computation ``name`` on ``key_parts`` (picklable values: parameter
    sets, numbers, strings, the keys of upstream results); 32 hex digits."""
    h = hashlib.sha256(name.encode() + b"\0" + source_fingerprint().encode())
    h.update(pickle.dumps(key_parts, protocol=5))
    return h.hexdigest()[:32]


def _path(name: str, key: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    return cache_dir() / _DIR / f"{safe}-{key}{_SUFFIX}"


def cached(name: str, key_parts: tuple, fn: Callable[..., Any], *args,
           use: bool | None = None) -> tuple[Any, str, bool]:
    """``fn(*args)``, or its stored result for the same ``name``, ``key_parts`` and source.

    Parameters
    ----------
    name : str
        The computation (part of the key and of the file name).
    key_parts : tuple
        Everything the result depends on besides the source (see the module docstring);
        ``args`` are not hashed.
    fn, args
        The computation; its result must be picklable to be stored (else it is returned
        and not stored).
    use : bool, optional
        Read and write the cache (default :func:`enabled`).

    Returns
    -------
    (result, key, hit)
        ``hit`` True when the result came from the cache.
    """
    key = result_key(name, key_parts)
    if not (enabled() if use is None else use):
        return fn(*args), key, False
    path = _path(name, key)
    if path.is_file():
        try:
            with path.open("rb") as fh, ca.global_unpickle_context():
                return pickle.load(fh), key, True
        except Exception:         # a truncated or foreign entry: recompute and replace
            path.unlink(missing_ok=True)
    out = fn(*args)
    try:
        data = _dumps(out)
    except Exception:             # not picklable (CasADi raises a bare Exception): not kept
        return out, key, False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".part-", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
        _prune(path)
    except OSError:               # a read-only or full cache: the result still counts
        pass
    return out, key, False


def _prune(path: Path) -> None:
    """Keep the :data:`KEEP` newest entries of ``path``'s computation."""
    stem = path.name.rsplit("-", 1)[0]
    entries = sorted(path.parent.glob(f"{stem}-*{_SUFFIX}"), key=lambda p: p.stat().st_mtime,
                     reverse=True)
    for old in entries[KEEP:]:
        old.unlink(missing_ok=True)


def _state_space(A, B, C, D, dt, inputs, outputs, states, name):
    """A python-control StateSpace rebuilt from its matrices and signal names."""
    import control

    return control.ss(A, B, C, D, dt, inputs=inputs, outputs=outputs, states=states,
                      name=name)


def _reduce_state_space(sys_):
    # python-control 0.10 keeps local lambdas in a StateSpace, which pickle refuses
    return _state_space, (sys_.A, sys_.B, sys_.C, sys_.D, sys_.dt, sys_.input_labels,
                          sys_.output_labels, sys_.state_labels, sys_.name)


def _dumps(obj) -> bytes:
    """``obj`` pickled: CasADi expressions inside CasADi's pickle context, python-control
    state-space systems by their matrices and signal names."""
    import copyreg
    import io

    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=5)
    table = copyreg.dispatch_table.copy()
    control = sys.modules.get("control")
    if control is not None:
        table[control.StateSpace] = _reduce_state_space
    pickler.dispatch_table = table
    with ca.global_pickle_context():
        pickler.dump(obj)
    return buf.getvalue()


_FILES = "files"
_MANIFEST = "manifest.txt"


def _files_path(name: str, key: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    return cache_dir() / _FILES / f"{safe}-{key}"


def stored_files(name: str, key: str) -> list[Path] | None:
    """The files stored by :func:`store_files` under ``name`` and ``key`` (a result's key:
    files drawn from that result, such as its figures), or None when there are none."""
    entry = _files_path(name, key)
    try:
        names = (entry / _MANIFEST).read_text().split("\n")
    except OSError:
        return None
    files = [entry / n for n in names if n]
    return files if all(f.is_file() for f in files) else None


def store_files(name: str, key: str, files: list[Path]) -> None:
    """Keep copies of ``files`` under ``name`` and ``key`` (complete or not at all: copied
    into a temporary directory that is renamed; the newest :data:`KEEP` entries of each
    name are kept). A read-only or full cache is silently skipped."""
    import shutil

    entry = _files_path(name, key)
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".part-", dir=entry.parent))
        for f in files:
            shutil.copyfile(f, tmp / f.name)
        (tmp / _MANIFEST).write_text("\n".join(f.name for f in files))
        if entry.exists():
            shutil.rmtree(entry, ignore_errors=True)
        os.replace(tmp, entry)
        stem = entry.name.rsplit("-", 1)[0]
        entries = sorted(entry.parent.glob(f"{stem}-*"), key=lambda p: p.stat().st_mtime,
                         reverse=True)
        for old in entries[KEEP:]:
            shutil.rmtree(old, ignore_errors=True)
    except OSError:
        pass


def result_cache_info() -> ResultCacheInfo:
    """The result cache's directory, entries and total size."""
    path = cache_dir() / _DIR
    files = list(path.glob(f"*{_SUFFIX}")) if path.is_dir() else []
    return ResultCacheInfo(path, len(files), sum(p.stat().st_size for p in files))


def clear_results() -> ResultCacheInfo:
    """Delete the stored results (and partial writes); return what was there."""
    import shutil

    info = result_cache_info()
    if info.path.is_dir():
        for p in [*info.path.glob(f"*{_SUFFIX}"), *info.path.glob(".part-*")]:
            p.unlink(missing_ok=True)
    shutil.rmtree(cache_dir() / _FILES, ignore_errors=True)
    return info
