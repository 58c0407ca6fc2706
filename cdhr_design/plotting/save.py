"""Saving a figure through the package's atomic writer.

Rendering goes through the figure's own canvas into memory, so it works with whatever
backend the process has (or none, for a bare :class:`matplotlib.figure.Figure`) and
never chooses one."""

from __future__ import annotations

import io
from pathlib import Path

from ..fileio import atomic_write_bytes

__all__ = ["save_figure"]


def save_figure(fig, path: str | Path, *, dpi: float = 110) -> Path:
    """Render ``fig`` in memory and write it with :func:`cdhr_design.fileio.atomic_write`.

    The file appears complete or not at all, with the permissions of any new file
    (``0o666 & ~umask``); missing parent folders are created.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        Target file; its suffix (``.png``, ``.svg``, ``.pdf``) chooses the format.
    dpi : float
        Resolution, dots per inch.

    Returns
    -------
    Path
        The target.
    """
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    path = Path(path)
    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # left by ``fig.tight_layout()``: the layout is done, but any engine makes savefig
        # draw the whole figure once more before rendering it (a third of the drawing)
        fig.set_layout_engine(None)
    fmt = path.suffix[1:].lower() or None
    # PNG at zlib level 1, not Pillow's 6: 11 % less time per figure (25 of 235 ms on a
    # six-axes figure), files 16 % larger (measured); the report writes about 40 of them
    extra = {"pil_kwargs": {"compress_level": 1}} if fmt == "png" else {}
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, **extra)
    return atomic_write_bytes(path, buf.getvalue())
