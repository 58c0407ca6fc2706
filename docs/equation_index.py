"""Build ``docs/equations.md``: every equation of the dissertation the code cites, with
the module and function that cite it.

The code cites an equation as ``eq. (2.22)``, several as ``eqs. (2.17), (2.22)`` or a
range as ``eqs. (2.33)-(2.35)`` (in a docstring or a comment). This script reads the
package's source with :mod:`ast` (nothing is imported), maps each citation to the
innermost function or class around it, and writes the table. The dissertation's own
equation numbers and the start of each equation are kept beside it in
``docs/dissertation_equations.txt`` (made from the specification text when it is
available), so the test (``tests/test_equations.py``) can check every cited number
exists without the specification.

Usage::

    python docs/equation_index.py [--spec PATH]     # rewrites both files
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "cdhr_design"
INDEX = ROOT / "docs" / "equations.md"
NUMBERS = ROOT / "docs" / "dissertation_equations.txt"
SPEC = ROOT.parent / "shared" / "spec" / "000_832f41d00663687e.txt"

_NUM = r"(?:[1-6]|A|B)\.\d{1,2}"
#: a citation: ``eq. (2.22)`` or ``eqs. (2.17), (2.22) and (2.25)`` or ``eqs. (1.1)-(1.4)``
CITATION = re.compile(rf"\beqs?\. \(({_NUM})\)((?:(?:, | and |-|–)\({_NUM}\))*)")
_MORE = re.compile(rf"(, | and |-|–)\(({_NUM})\)")
#: an equation number inside a display block: ``\quad (2.22)``, ``(\text{B.5})``, ``\tag{2.36}``
_SPEC_EQ = re.compile(rf"\\quad \((?:\\text\{{)?({_NUM})\}}?\)|\\tag\{{({_NUM})\}}")
_BLOCK = re.compile(r"\$\$(.+?)\$\$", re.S)


def _key(num: str) -> tuple:
    chap, n = num.split(".")
    return (chap.isalpha(), chap, int(n))


def spec_equations(text: str) -> dict[str, str]:
    """Equation number -> the first 72 characters of its LaTeX, from the dissertation's
    display blocks (``$$ ... $$``)."""
    out: dict[str, str] = {}
    for block in _BLOCK.finditer(text):
        body = block.group(1)
        for m in _SPEC_EQ.finditer(body):
            num = m.group(1) or m.group(2)
            excerpt = re.sub(r"\s+", " ", _SPEC_EQ.sub("", body)).strip().rstrip(",.")
            excerpt = re.sub(r"(\\quad|\\,|\s)+$", "", excerpt)
            out.setdefault(num, excerpt[:72] + ("..." if len(excerpt) > 72 else ""))
    return dict(sorted(out.items(), key=lambda kv: _key(kv[0])))


def read_numbers(path: Path = NUMBERS) -> dict[str, str]:
    """The stored ``number<TAB>excerpt`` list of the dissertation's equations."""
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            num, _, excerpt = line.partition("\t")
            out[num] = excerpt
    return out


def expand(first: str, rest: str) -> list[str]:
    """Numbers of one citation; a range ``(a)-(b)`` in one chapter lists every number."""
    nums = [first]
    for sep, num in _MORE.findall(rest):
        if sep in "-–" and num.split(".")[0] == nums[-1].split(".")[0]:
            chap = num.split(".")[0]
            lo, hi = int(nums[-1].split(".")[1]), int(num.split(".")[1])
            nums += [f"{chap}.{k}" for k in range(lo + 1, hi + 1)]
        else:
            nums.append(num)
    return nums


def _scopes(tree: ast.Module) -> list[tuple[int, int, str]]:
    """(first line, last line, qualified name) of every function and class."""
    out = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                out.append((first, child.end_lineno, name))
                visit(child, name + ".")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def citations(pkg: Path = PKG) -> dict[str, set[tuple[str, str]]]:
    """Equation number -> {(module, function or '(module)')} citing it."""
    out: dict[str, set[tuple[str, str]]] = defaultdict(set)
    for path in sorted(pkg.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        module = ".".join(path.relative_to(pkg.parent).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        scopes = _scopes(ast.parse(text))
        for lineno, line in enumerate(text.splitlines(), start=1):
            for m in CITATION.finditer(line):
                inner = [s for s in scopes if s[0] <= lineno <= s[1]]
                where = max(inner, key=lambda s: s[0])[2] if inner else "(module)"
                for num in expand(m.group(1), m.group(2)):
                    out[num].add((module, where))
    return dict(sorted(out.items(), key=lambda kv: _key(kv[0])))


def render(cited: dict[str, set[tuple[str, str]]], numbers: dict[str, str]) -> str:
    """The markdown of ``docs/equations.md``."""
    lines = ["# Equation index", "",
             "Every equation of the dissertation the code cites (`eq. (N.M)` in a docstring "
             "or comment), with the module and function that cite it. Generated by "
             "`python docs/equation_index.py` from the source; `tests/test_equations.py` "
             "checks it is current and that every number exists in the dissertation.", "",
             f"{len(cited)} of the dissertation's {len(numbers)} numbered equations are "
             "cited.", "",
             "| eq. | dissertation | module | function |", "|---|---|---|---|"]
    for num, sites in cited.items():
        excerpt = numbers.get(num, "**not in the dissertation**").replace("|", r"\|")
        for k, (module, func) in enumerate(sorted(sites)):
            lines.append(f"| ({num}) | {f'`{excerpt}`' if k == 0 else ''} | `{module}` | "
                         f"`{func}` |")
    missing = [n for n in numbers if n not in cited]
    lines += ["", "Not cited: " + ", ".join(f"({n})" for n in missing) + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spec", type=Path, default=SPEC,
                    help="the dissertation's text (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.spec.exists():
        numbers = spec_equations(args.spec.read_text(encoding="utf-8"))
        NUMBERS.write_text("# equation number<TAB>start of the equation, from "
                           f"{args.spec.name}\n" + "".join(
                               f"{k}\t{v}\n" for k, v in numbers.items()), encoding="utf-8")
    else:
        print(f"{args.spec} not found: keeping {NUMBERS.name}", file=sys.stderr)
        numbers = read_numbers()
    INDEX.write_text(render(citations(), numbers), encoding="utf-8")
    print(f"wrote {INDEX.relative_to(ROOT)} and {NUMBERS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
