"""STL / DXF export of designed pulleys (mm, atomic, nothing written when infeasible)."""

from __future__ import annotations

import ezdxf
import numpy as np
import pytest
import trimesh

from cdhr_design.pulley.export import (
    PulleyExportError,
    export_dxf,
    export_pulleys,
    export_stl,
)


def test_stl_watertight_with_expected_volume(tmp_path, pendulum_report):
    res = pendulum_report["convex"]
    t, bore = 0.012, 0.004
    info = export_stl(res, 1, tmp_path / "p1.stl", thickness=t, bore_radius=bore)
    mesh = trimesh.load(tmp_path / "p1.stl")
    assert mesh.is_watertight and info.watertight
    area_mm2 = res.pulleys[0].geometry.area * 1e6
    expected = (area_mm2 - np.pi * (1e3 * bore) ** 2) * 1e3 * t      # mm^3
    assert mesh.volume == pytest.approx(expected, rel=0.01)
    ext = mesh.bounds[1] - mesh.bounds[0]
    assert ext[2] == pytest.approx(12.0)                              # millimetres
    assert 60 < ext[0] < 80                                           # pulley ~ 45 mm radius
    assert list(tmp_path.iterdir()) == [tmp_path / "p1.stl"]          # no temporary left


def test_dxf_is_a_closed_polyline(tmp_path, generic_report):
    res = generic_report["refined"]
    export_dxf(res, 2, tmp_path / "p2.dxf", bore_radius=0.004)
    doc = ezdxf.readfile(tmp_path / "p2.dxf")
    polys = doc.modelspace().query("LWPOLYLINE")
    assert len(polys) == 1 and polys[0].closed
    pts = np.array([p[:2] for p in polys[0].get_points()])
    assert np.allclose(pts, res.pulleys[1].outline * 1e3)
    assert len(doc.modelspace().query("CIRCLE")) == 1


def test_infeasible_design_writes_nothing(tmp_path, generic_report):
    res = generic_report["analytic"]
    with pytest.raises(PulleyExportError, match="infeasible"):
        export_stl(res, 1, tmp_path / "a.stl")
    with pytest.raises(PulleyExportError, match="infeasible"):
        export_dxf(res, 2, tmp_path / "a.dxf")
    with pytest.raises(PulleyExportError, match="infeasible"):
        export_pulleys(res, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_bore_too_large_and_all_or_nothing(tmp_path, pendulum_report):
    res = pendulum_report["convex"]
    with pytest.raises(PulleyExportError, match="does not fit"):
        export_pulleys(res, tmp_path / "out", bore_radius=0.05)
    assert not (tmp_path / "out").exists()
    infos = export_pulleys(res, tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "pendulum_convex_p1.dxf", "pendulum_convex_p1.stl",
        "pendulum_convex_p2.dxf", "pendulum_convex_p2.stl"]
    assert all(i.path.exists() for i in infos)
