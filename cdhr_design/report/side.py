"""The report's second process: the independent sections computed beside the main one.

Each section's result comes back through a file in a private temporary directory as soon
as it is done, and a pipe carries only the notices, so the main process runs no helper
thread (a process pool would start one to collect its results).  With no thread, the main
process may fork its own workers too (:func:`~cdhr_design.cores.start_method`): the
validation sweep's pool starts with the loaded models instead of importing them again.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import shutil
import tempfile
import traceback
from pathlib import Path

__all__ = ["SideProcess"]


class SideProcess:
    """Run ``sections`` (``{name: (fn, args)}``) one after the other in a second process.

    ``runner(name, key_parts, fn, args, use_cache)`` computes one section and returns
    ``(result, seconds, key, from_cache)``; ``keys[name]`` are the section's key parts.
    :meth:`finished` hands back the sections done so far; :meth:`close` ends the process
    (it is stopped if it is still running, e.g. after an error in the main process).
    """

    def __init__(self, sections: dict[str, tuple], keys: dict[str, tuple], use_cache: bool,
                 runner, method: str):
        self._dir = Path(tempfile.mkdtemp(prefix="cdhr-report-side-"))
        ctx = mp.get_context(method)
        self._recv, send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_run, name="cdhr-report-side",
                                 args=(list(sections.items()), keys, use_cache, runner, send,
                                       str(self._dir)))
        self._proc.start()
        send.close()                       # the child holds the only sending end now
        self.pending = set(sections)

    def finished(self, wait: bool) -> list[tuple]:
        """The sections done since the last call, as ``(name, result, seconds, key,
        from_cache)``; with ``wait``, every remaining one (blocking until it is done).

        An exception raised by a section is raised here (with a note naming it); the
        process ending without its results raises :class:`RuntimeError`."""
        out = []
        while self.pending and (wait or self._recv.poll()):
            try:
                msg = self._recv.recv()
            except EOFError:
                self._proc.join()
                raise RuntimeError(
                    f"the report's second process ended (exit code {self._proc.exitcode}) "
                    f"before its sections {', '.join(sorted(self.pending))}") from None
            if msg[0] == "error":
                _, name, exc = msg
                exc.add_note(f"(raised by the report section {name!r} in its second process)")
                raise exc
            _, name, path, seconds, key, hit = msg
            with open(path, "rb") as f:
                result = pickle.load(f)
            os.remove(path)
            self.pending.discard(name)
            out.append((name, result, seconds, key, hit))
        return out

    def close(self) -> None:
        """End the process (stopped if still running) and remove its directory."""
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join()
        self._recv.close()
        shutil.rmtree(self._dir, ignore_errors=True)


def _run(items, keys, use_cache, runner, conn, directory) -> None:
    """The second process: each section, its result written to a file, a notice sent."""
    try:
        for name, (fn, args) in items:
            try:
                result, seconds, key, hit = runner(name, keys[name], fn, args, use_cache)
            except Exception as exc:  # noqa: BLE001 - handed to the main process
                exc.add_note("in the second process:\n" + traceback.format_exc().rstrip())
                try:
                    pickle.dumps(exc)
                except Exception:  # noqa: BLE001 - an exception that cannot travel
                    exc = RuntimeError(f"{type(exc).__name__}: {exc}")
                conn.send(("error", name, exc))
                return
            path = os.path.join(directory, f"{name}.pickle")
            with open(path, "wb") as f:
                pickle.dump(result, f, protocol=pickle.HIGHEST_PROTOCOL)
            conn.send(("done", name, path, seconds, key, hit))
    except KeyboardInterrupt:           # Ctrl-C reaches both processes: the main one says so
        pass
    finally:
        conn.close()
