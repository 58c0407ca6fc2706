"""Command-line values: numeric flag types that refuse what no command can use (NaN, 0
intervals, a negative seed) with argparse's one-line message, the output targets each
command writes (checked before any work starts), and the one-line parser error.

Imports only the standard library, so ``cdhr --help`` stays instant."""

from __future__ import annotations

import argparse
import math
import re
import sys

__all__ = ["OneLineParser", "finite_float", "join_negative_values", "nonnegative_float",
           "nonnegative_int", "outputs", "positive_float", "positive_int"]


def _number(text: str, kind: type) -> float | int:
    try:
        value = kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number (no NaN, no infinity)."""
    return _number(text, float)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    v = _number(text, float)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    v = _number(text, float)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """An integer >= 1 (a count, a joint number)."""
    v = _number(text, int)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return v


def nonnegative_int(text: str) -> int:
    """An integer >= 0 (a seed)."""
    v = _number(text, int)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``cdhr COMMAND: error: ...``, exit
    2 (argparse prints the usage block first; ``--help`` still shows it), and whose help
    shows every flag's default."""

    def __init__(self, *args, **kw):
        kw.setdefault("formatter_class", _Help)
        super().__init__(*args, **kw)

    def error(self, message: str):
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


class _Help(argparse.HelpFormatter):
    """argparse's help with ``(default: X)`` appended where a flag has a default that the
    help text does not already state."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (action.default not in (None, False, argparse.SUPPRESS) and "default" not in text
                and action.option_strings):
            text += " (default: %(default)s)"
        return text


#: flags whose value may start with a minus sign (a negative angle): ``--pose -1.57,0``
#: is read as ``--pose=-1.57,0`` instead of argparse's "expected one argument"
NEGATIVE_VALUE_FLAGS = ("--pose", "--trajectory", "--outer-gains", "--damping-range")
_NUMERIC_START = re.compile(r"^-(\d|\.\d)")


def join_negative_values(argv: list[str]) -> list[str]:
    """``argv`` with ``FLAG -1.5,...`` written as ``FLAG=-1.5,...`` for the flags of
    :data:`NEGATIVE_VALUE_FLAGS` taking one value (the two-value flags are left alone:
    argparse reads ``-1.5`` as a number once the parser has no option that looks like
    one)."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok in ("--pose", "--trajectory") and i + 1 < len(argv)
                and _NUMERIC_START.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


#: figure file types (see cdhr_design.fileio.FIGURE_SUFFIXES; repeated here so that the
#: parser imports nothing of the package)
FIGURES = (".png", ".pdf", ".svg")


def outputs(*targets: tuple[str, str, tuple[str, ...]]) -> tuple:
    """Output targets of a command for ``set_defaults(outputs=...)``: (attribute, kind,
    accepted suffixes); the CLI checks each given one before the command runs
    (:func:`check_target`). Kinds: ``"file"``, ``"dir"``, and for ``--plot``
    ``"figure"`` (a command with one figure: a figure file, or a folder it is written
    into) and ``"figures"`` (several figures: a folder)."""
    return tuple(targets)


def check_target(value: str, flag: str, kind: str, suffixes: tuple[str, ...]):
    """Check one output target before the command runs (one line naming the flag)."""
    from pathlib import Path

    from ..errors import InputError
    from ..fileio import check_output

    if kind in ("figure", "figures"):
        suffix = Path(value).suffix.lower()
        if suffix in FIGURES:
            if kind == "figures":
                raise InputError(f"{flag} {value}: this command writes several figures; "
                                 "give a folder")
            return check_output(value, flag, kind="file", suffixes=FIGURES)
        if suffix:
            raise InputError(f"{flag} {value}: expected a folder or a figure file ending "
                             f"in {', '.join(FIGURES)}")
        return check_output(value, flag, kind="dir")
    return check_output(value, flag, kind=kind, suffixes=suffixes)


def figure_path(value: str, name: str):
    """Where a command's one figure goes for ``--plot VALUE``: VALUE itself when it names
    a figure file (.png, .pdf, .svg), else the file ``name`` in the folder VALUE -- the
    same rule in every command."""
    from pathlib import Path

    p = Path(value)
    return p if p.suffix.lower() in FIGURES else p / name
