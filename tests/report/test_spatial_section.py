"""The report's spatial-robot section (issue 19), quick form, computed once: the plan it
shows meets the task, its clearances agree with an independent closed-form distance, the
bench parameters agree with Tables 5.2 / 5.3, and what it writes is complete and
self-contained."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdhr_design.params import load_robot
from cdhr_design.report.compute import spatial_report
from cdhr_design.report.spatial import spatial_section
from cdhr_design.report.spatial_html import spatial_figure_jobs, spatial_html


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("spatial_section")
    sec = spatial_section(fast=True)
    for _cost, job in spatial_figure_jobs(sec, out):
        job()
    return sec, spatial_html(sec), out


def test_the_plan_meets_the_task(written):
    """Issue 19: every checkpoint within 5 mm of the kinematic plan, every clearance of the
    independent check positive, and the section says so with the numbers in mm."""
    sec, page, _ = written
    assert sec.plan.robot.name == "spatial5_concept"
    assert sec.plan.checkpoints and all(c.distance <= 5e-3 for c in sec.plan.checkpoints)
    assert all(v > 0 for v in sec.clearance.min_clearance.values())
    for c in sec.plan.checkpoints:
        assert f"<td>{c.name}</td><td>{1e3 * c.distance:.3g}</td>" in page


def test_sphere_clearance_agrees_with_the_closed_form(written):
    """The nozzle (a sphere): the least distance of every link segment from its centre,
    in closed form from the plan's joint points, minus radius and safety, equals the
    section's independent check (which samples the links every 5 mm) to 0.1 mm."""
    sec, _, _ = written
    nozzle = next(o for o in sec.plan.scenario.obstacles if o.name == "nozzle")
    c = np.asarray(nozzle.centre, float)
    pts = np.asarray(sec.plan.points, float)                # (samples, points, 3)
    a, b = pts[:, :-1], pts[:, 1:]
    ab = b - a
    t = np.clip(np.einsum("spk,spk->sp", c - a, ab)
                / np.maximum(np.einsum("spk,spk->sp", ab, ab), 1e-300), 0.0, 1.0)
    d = np.linalg.norm(a + t[..., None] * ab - c, axis=-1).min()
    want = d - nozzle.radius - nozzle.safety
    assert sec.clearance.min_clearance["nozzle"] == pytest.approx(want, abs=1e-4)


def test_bench_parameters_agree_with_tables_5_2_and_5_3(written):
    """Each identified parameter, referred to the rest tension as the tables are, lies
    within two published 95 % half-widths of Table 5.2 / 5.3's value; the filtered log
    lies inside the identified model's 95 % band for at least 95 % of its samples."""
    sec, page, _ = written
    rows = sec.bench.parameter_rows()
    assert len(rows) >= 2
    for name, _unit, pub, half, _truth, _val, _h, referred in rows:
        assert abs(referred - pub) <= 2 * half, name
        assert f"<td>{name}</td>" in page
    assert np.all(sec.bench.coverage >= 0.95)


def test_modes_and_summary(written):
    """The rest pose's cable-link modes are lightly damped oscillations (0 < zeta < 1,
    positive frequencies, least damped first); the summary is plain JSON (no NaN)."""
    sec, _, _ = written
    freqs, zetas = np.array(sec.modes).T
    assert np.all(freqs > 0) and np.all((zetas > 0) & (zetas < 1))
    assert np.all(np.diff(zetas) >= 0)
    doc = json.loads(json.dumps(sec.to_dict(), allow_nan=False))
    assert doc["plan"]["passed"] is True and doc["fast"] is True
    assert set(doc["plan"]["independent_clearance_m"]) == set(sec.clearance.min_clearance)


def test_files_are_written_and_the_3d_view_is_self_contained(written):
    """The figures are PNGs, the interactive view an HTML page with its script inline (no
    script or stylesheet fetched from elsewhere), and the page links both."""
    _, page, out = written
    for name in ("spatial_plan_3d.png", "spatial_bench.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'src="{name}"' in page
    view = (out / "spatial_plan_3d.html").read_text()
    assert "<script" in view and 'src="http' not in view and "<link" not in view
    assert 'href="spatial_plan_3d.html"' in page


def test_which_reports_have_the_section():
    """The default robot's and a spatial robot's reports carry it, the rig's does not."""
    assert spatial_report(load_robot("planar6_ansaldo"))
    assert spatial_report(load_robot("spatial5_concept"))
    assert not spatial_report(load_robot("two_link_rig"))
