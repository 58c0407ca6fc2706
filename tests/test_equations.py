"""The equation index (docs/equations.md) is current, every equation the code cites
exists in the dissertation, and the citations are written one way (``eq. (2.22)``)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("equation_index",
                                               ROOT / "docs" / "equation_index.py")
eqi = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(eqi)


def test_the_stored_equation_numbers_are_the_dissertations():
    if not eqi.SPEC.exists():
        pytest.skip(f"the dissertation's text is not at {eqi.SPEC}")
    assert eqi.spec_equations(eqi.SPEC.read_text(encoding="utf-8")) == eqi.read_numbers()


def test_every_cited_equation_exists_and_maps_to_code():
    numbers = eqi.read_numbers()
    cited = eqi.citations()
    assert len(numbers) > 120                       # chapters 1-5 and appendix B
    assert set(cited) - set(numbers) == set()
    for num, sites in cited.items():
        for module, func in sites:
            assert module.startswith("cdhr_design"), (num, module)
            assert func                             # a function, class or "(module)"


def test_the_index_is_current():
    assert (ROOT / "docs" / "equations.md").read_text(encoding="utf-8") == \
        eqi.render(eqi.citations(), eqi.read_numbers()), \
        "docs/equations.md is stale: run python docs/equation_index.py"


def test_the_parser_reads_each_citation_form():
    cite = "M q'' = tau, eq. (2.40); eqs. (2.17), (2.22) and (2.25); eqs. (1.1)-(1.4)"
    found = [eqi.expand(m.group(1), m.group(2)) for m in eqi.CITATION.finditer(cite)]
    assert found == [["2.40"], ["2.17", "2.22", "2.25"], ["1.1", "1.2", "1.3", "1.4"]]
    text = "a $$x = 1, \\quad (2.3)$$ and $$\\begin{aligned} y \\end{aligned} \\tag{2.36}$$"
    assert list(eqi.spec_equations(text)) == ["2.3", "2.36"]


#: a citation not in the index's form: "eq. 2.22", "eqs. 5.7, 5.8", "Eq. (2.22)"
_OTHER_FORM = re.compile(r"\b(?:[Ee]qs?\.|[Ee]quations?) ?(?!\()(?:[1-6AB]\.\d{1,2})\b|"
                         r"\bEqs?\. \(")


def test_citations_are_written_one_way():
    bad = []
    for path in sorted((ROOT / "cdhr_design").rglob("*.py")):
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if _OTHER_FORM.search(line):
                bad.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert bad == []
