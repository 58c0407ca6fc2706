"""Compiled CasADi code, built once and kept between runs.

A CasADi Function is turned into C (``CodeGenerator``), compiled by the system's C
compiler into a shared library and loaded back (``casadi.external``).  The library is
kept in a user-level cache directory under the SHA-256 of the generated C source, the
compiler command and the CasADi version, so the same expression is compiled once per
machine, whatever process asks for it (a sweep's pool workers, the next ``cdhr report``),
and a changed expression can never load a stale library.  Nothing is written to the
working directory: the sources and objects live in a temporary directory inside the
cache, and a library appears under its final name only when complete (``os.replace``).

Cache directory: ``$CDHR_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/cdhr_design``, else
``~/.cache/cdhr_design``.  ``cdhr cache info`` and ``cdhr cache clear`` show and empty it.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .errors import SolverError

__all__ = ["CacheInfo", "CompileError", "cache_dir", "cache_info", "clear_cache",
           "compiled", "compiled_if_possible", "have_compiler"]

_SUFFIX = ".so"
_MARKER = "CACHEDIR.TAG"  # the cache-directory tag of bford.info/cachedir, also our marker


class CompileError(SolverError):
    """The C compiler failed on generated code (its command and message are given)."""


@dataclass(frozen=True)
class CacheInfo:
    """Contents of the compile cache: its directory, the libraries and their size [bytes]."""

    path: Path
    entries: int
    size_bytes: int

    def __str__(self) -> str:
        return (f"{self.path}: {self.entries} compiled function"
                f"{'' if self.entries == 1 else 's'}, {self.size_bytes / 1e6:.1f} MB")


def cache_dir() -> Path:
    """The cache directory (not created): ``$CDHR_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/cdhr_design``, else ``~/.cache/cdhr_design``."""
    env = os.environ.get("CDHR_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "cdhr_design"


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC", "gcc"))


def have_compiler() -> bool:
    """A C compiler (``$CC``, default ``gcc``) is on PATH."""
    cmd = _compiler()
    return bool(cmd) and shutil.which(cmd[0]) is not None


def _ensure_dir() -> Path:
    path = cache_dir()
    path.mkdir(parents=True, exist_ok=True)
    tag = path / _MARKER
    if not tag.exists():
        tag.write_text("Signature: 8a477f597d28d172789f06886806bc55\n"
                       "# cdhr_design compile cache: compiled CasADi functions; safe to delete\n")
    return path


def compiled(fun: ca.Function, flags: tuple[str, ...] = ("-O1",),
             jacobian: bool = False) -> ca.Function:
    """The compiled equivalent of ``fun`` (same inputs, outputs and sparsity).

    Parameters
    ----------
    fun : casadi.Function
        A Function that supports code generation (SX/MX expressions, ``map``,
        ``mapaccum``; not plugins such as CVODES).
    flags : tuple of str
        Compiler optimisation flags; part of the cache key.
    jacobian : bool
        Also compile ``fun.jacobian()`` into the library (as ``jac_<name>``, where
        ``casadi.external`` finds it): the loaded function then has compiled
        derivatives, which a library without them lacks (an integrator's Newton matrix,
        e.g.).

    Returns
    -------
    casadi.Function
        ``casadi.external`` of the cached shared library.

    Raises
    ------
    CompileError
        If the library is not in the cache and no C compiler is on PATH, or the
        compilation fails.
    """
    name = fun.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(fun)
    if jacobian:
        gen.add(fun.jacobian())
    source = gen.dump()
    cmd = [*_compiler(), *flags, "-fPIC", "-shared"]
    key = hashlib.sha256("\0".join([ca.__version__, " ".join(cmd), source]).encode())
    root = _ensure_dir()
    lib = root / f"{name}_{key.hexdigest()[:24]}{_SUFFIX}"
    if not lib.exists():
        if not have_compiler():
            raise CompileError(f"no C compiler: {' '.join(_compiler()) or '$CC'!r} is not on "
                               "PATH (set CC or install gcc)")
        with tempfile.TemporaryDirectory(prefix=".build-", dir=root) as tmp:
            src, out = Path(tmp) / f"{name}.c", Path(tmp) / f"{name}{_SUFFIX}"
            src.write_text(source)
            proc = subprocess.run([*cmd, str(src), "-o", str(out), "-lm"], cwd=tmp,
                                  capture_output=True, text=True)
            if proc.returncode != 0 or not out.exists():
                raise CompileError(f"compiling {name!r} failed ({' '.join(cmd)}, exit "
                                   f"{proc.returncode}): {proc.stderr.strip()[-500:]}")
            os.chmod(out, 0o644)
            os.replace(out, lib)
    return ca.external(name, str(lib))


def compiled_if_possible(fun: ca.Function) -> ca.Function:
    """:func:`compiled` of ``fun`` where a C compiler is and compiles it, else ``fun``
    itself (the same numbers from CasADi's virtual machine, slower)."""
    if not have_compiler():
        return fun
    try:
        return compiled(fun)
    except CompileError:            # a broken compiler: the virtual machine
        return fun


def cache_info() -> CacheInfo:
    """The cache's directory, number of compiled libraries and their total size."""
    path = cache_dir()
    libs = list(path.glob(f"*{_SUFFIX}")) if path.is_dir() else []
    return CacheInfo(path, len(libs), sum(p.stat().st_size for p in libs))


def clear_cache() -> CacheInfo:
    """Delete the libraries and build leftovers this module wrote; return what was there.

    Only a directory carrying this module's tag file is touched, and in it only the
    compiled libraries and ``.build-*`` directories.
    """
    info = cache_info()
    path = info.path
    if path.is_dir() and (path / _MARKER).exists():
        for lib in path.glob(f"*{_SUFFIX}"):
            lib.unlink(missing_ok=True)
        for tmp in path.glob(".build-*"):
            shutil.rmtree(tmp, ignore_errors=True)
    return info
