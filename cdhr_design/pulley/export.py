"""Export of designed pulleys: STL solid (extruded outline with shaft bore) and DXF.

The exported shape is the closed outline of :class:`~cdhr_design.pulley.PulleyResult`:
the designed arc joined by the smooth convex closure (the dashed curves of Figs. 4.4,
4.7), in the joint frame, converted to **millimetres**. Files are written atomically (to a
temporary file in the target directory, then renamed); an infeasible design, or a bore
that does not fit, raises :class:`PulleyExportError` and writes nothing.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fileio import atomic_write
from .result import MethodResult, PulleyResult

__all__ = ["ExportInfo", "PulleyExportError", "export_dxf", "export_files", "export_pulleys",
           "export_stl", "pulley_solid"]

_MM = 1e3


class PulleyExportError(InputError):
    """A pulley cannot be exported (infeasible design, bore too large, bad argument)."""


@dataclass(frozen=True)
class ExportInfo:
    """What was written.

    Parameters
    ----------
    path : Path
        File written.
    format : str
        ``stl`` or ``dxf``.
    method : str
        Design method.
    pulley : int
        Pulley number.
    area_mm2 : float
        Outline area, mm^2.
    volume_mm3 : float or None
        Solid volume (STL), mm^3.
    watertight : bool or None
        Mesh is closed and manifold (STL).
    n_points : int
        Outline points.
    """

    path: Path
    format: str
    method: str
    pulley: int
    area_mm2: float
    volume_mm3: float | None
    watertight: bool | None
    n_points: int


def pulley_solid(result: MethodResult, pulley: int, *, thickness: float = 0.01,
                 bore_radius: float = 0.004, bore_segments: int = 96):
    """The pulley as a watertight trimesh solid in millimetres.

    Parameters
    ----------
    result : MethodResult
        A feasible design.
    pulley : int
        Pulley number (1-based).
    thickness : float
        Extrusion thickness, m.
    bore_radius : float
        Shaft bore radius about the joint axis, m (0: no bore).
    bore_segments : int
        Segments of the bore polygon.

    Returns
    -------
    trimesh.Trimesh
        Solid between z = 0 and z = thickness (mm).
    """
    import manifold3d
    import trimesh

    pr = _checked(result, pulley, bore_radius)
    if not thickness > 0:
        raise PulleyExportError(f"thickness must be positive, got {thickness:g} m")
    outline = _ccw(pr.outline * _MM)
    section = manifold3d.CrossSection([outline])
    if bore_radius > 0:
        section = section - manifold3d.CrossSection.circle(bore_radius * _MM, bore_segments)
    solid = manifold3d.Manifold.extrude(section, thickness * _MM)
    mesh = solid.to_mesh()
    tm = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3],
                         np.asarray(mesh.tri_verts), process=True)
    if not tm.is_watertight:
        raise PulleyExportError(f"pulley {pulley}: the extruded mesh is not watertight")
    return tm


def export_stl(result: MethodResult, pulley: int, path: str | Path, *,
               thickness: float = 0.01, bore_radius: float = 0.004,
               bore_segments: int = 96) -> ExportInfo:
    """Write one pulley as a binary STL solid (mm), atomically.

    Parameters
    ----------
    result : MethodResult
        A feasible design.
    pulley : int
        Pulley number (1-based).
    path : str or Path
        Target file.
    thickness : float
        Extrusion thickness, m.
    bore_radius : float
        Shaft bore radius, m.
    bore_segments : int
        Segments of the bore polygon.

    Returns
    -------
    ExportInfo

    Raises
    ------
    PulleyExportError
        Infeasible design or bore that does not fit (nothing is written).
    """
    data, info = _stl(result, pulley, Path(path), thickness, bore_radius, bore_segments)
    atomic_write({info.path: data})
    return info


def _stl(result: MethodResult, pulley: int, path: Path, thickness: float, bore_radius: float,
         bore_segments: int) -> tuple[bytes, ExportInfo]:
    """Binary STL content of one pulley and what it holds (nothing written)."""
    mesh = pulley_solid(result, pulley, thickness=thickness, bore_radius=bore_radius,
                        bore_segments=bore_segments)
    data = mesh.export(file_type="stl")
    pr = result.pulleys[pulley - 1]
    return data, ExportInfo(path, "stl", result.method, pulley, pr.geometry.area * _MM**2,
                            float(mesh.volume), bool(mesh.is_watertight), pr.outline.shape[0])


def export_dxf(result: MethodResult, pulley: int, path: str | Path, *,
               bore_radius: float = 0.004) -> ExportInfo:
    """Write one pulley outline as a closed DXF polyline (mm), atomically.

    Layers: ``PROFILE`` (closed LWPOLYLINE of the outline), ``BORE`` (circle about the
    joint axis, if ``bore_radius > 0``), ``ANCHOR`` (point where the cable is fixed).

    Parameters
    ----------
    result : MethodResult
        A feasible design.
    pulley : int
        Pulley number (1-based).
    path : str or Path
        Target file.
    bore_radius : float
        Shaft bore radius, m.

    Returns
    -------
    ExportInfo

    Raises
    ------
    PulleyExportError
        Infeasible design or bore that does not fit (nothing is written).
    """
    data, info = _dxf(result, pulley, Path(path), bore_radius)
    atomic_write({info.path: data})
    return info


def _dxf(result: MethodResult, pulley: int, path: Path, bore_radius: float
         ) -> tuple[bytes, ExportInfo]:
    """DXF content of one pulley outline and what it holds (nothing written)."""
    import ezdxf
    from ezdxf import units

    pr = _checked(result, pulley, bore_radius)
    pts = pr.outline * _MM
    doc = ezdxf.new("R2010")
    doc.units = units.MM
    for name, color in (("PROFILE", 7), ("BORE", 2), ("ANCHOR", 1)):
        doc.layers.add(name, color=color)
    msp = doc.modelspace()
    msp.add_lwpolyline([tuple(map(float, q)) for q in pts], close=True,
                       dxfattribs={"layer": "PROFILE"})
    if bore_radius > 0:
        msp.add_circle((0.0, 0.0), bore_radius * _MM, dxfattribs={"layer": "BORE"})
    msp.add_point(tuple(map(float, pts[0])), dxfattribs={"layer": "ANCHOR"})
    text = io.StringIO()
    doc.write(text)
    data = text.getvalue().encode(doc.output_encoding)
    return data, ExportInfo(path, "dxf", result.method, pulley, pr.geometry.area * _MM**2,
                            None, None, pts.shape[0])


def export_files(result: MethodResult, files: Mapping[str | Path, tuple[str, int]], *,
                 thickness: float = 0.01, bore_radius: float = 0.004,
                 bore_segments: int = 96) -> tuple[ExportInfo, ...]:
    """Write the given pulleys in the given formats: all files or none.

    Every file's content is built first; only then are they written together with
    :func:`cdhr_design.fileio.atomic_write`, so a pulley that cannot be exported (the
    bore does not fit it) leaves no file of the set behind.

    Parameters
    ----------
    result : MethodResult
        A feasible design.
    files : mapping of str or Path to (str, int)
        Target path -> (format ``"stl"`` or ``"dxf"``, pulley number, 1-based).
    thickness : float
        STL extrusion thickness, m.
    bore_radius : float
        Shaft bore radius, m.
    bore_segments : int
        Segments of the STL bore polygon.

    Returns
    -------
    tuple of ExportInfo
        One per file, in the given order.

    Raises
    ------
    PulleyExportError
        Unknown format, infeasible design or bore that does not fit (nothing is written).
    """
    built = []
    for target, (fmt, pulley) in files.items():
        path = Path(target)
        if fmt == "stl":
            built.append(_stl(result, pulley, path, thickness, bore_radius, bore_segments))
        elif fmt == "dxf":
            built.append(_dxf(result, pulley, path, bore_radius))
        else:
            raise PulleyExportError(f"unknown export format {fmt!r} (expected stl, dxf)")
    atomic_write({info.path: data for data, info in built})
    return tuple(info for _, info in built)


def export_pulleys(result: MethodResult, out_dir: str | Path, *,
                   formats: Sequence[str] = ("stl", "dxf"), thickness: float = 0.01,
                   bore_radius: float = 0.004, stem: str | None = None
                   ) -> tuple[ExportInfo, ...]:
    """Write every pulley of a design in the given formats: all files or none.

    Parameters
    ----------
    result : MethodResult
        A feasible design.
    out_dir : str or Path
        Directory (created if missing).
    formats : sequence of {"stl", "dxf"}
        File formats.
    thickness : float
        STL extrusion thickness, m.
    bore_radius : float
        Shaft bore radius, m.
    stem : str, optional
        File-name stem (default ``<spec>_<method>``); files are ``<stem>_p<j>.<fmt>``.

    Returns
    -------
    tuple of ExportInfo
    """
    for fmt in formats:
        if fmt not in ("stl", "dxf"):
            raise PulleyExportError(f"unknown export format {fmt!r} (expected stl, dxf)")
    for pr in result.pulleys:
        _checked(result, pr.index, bore_radius)
    out = Path(out_dir)
    stem = stem or f"{result.spec.name}_{result.method}".replace(" ", "_")
    return export_files(result, {out / f"{stem}_p{pr.index}.{fmt}": (fmt, pr.index)
                                 for pr in result.pulleys for fmt in formats},
                        thickness=thickness, bore_radius=bore_radius)


def _checked(result: MethodResult, pulley: int, bore_radius: float) -> PulleyResult:
    if not 1 <= pulley <= len(result.pulleys):
        raise PulleyExportError(f"pulley must be in 1..{len(result.pulleys)}, got {pulley}")
    mine = [f for f in result.failures if f.pulley == pulley]
    if mine or not result.feasible:
        f = (mine or list(result.failures))[0]
        raise PulleyExportError(
            f"method '{result.method}' pulley {pulley} is infeasible ({f.kind} at theta = "
            f"{f.angle_rad:.3f} rad): nothing written")
    pr = result.pulleys[pulley - 1]
    if bore_radius < 0:
        raise PulleyExportError(f"bore_radius must be >= 0, got {bore_radius:g} m")
    clearance = _distance_to_outline(pr.outline)
    if bore_radius >= clearance:
        raise PulleyExportError(f"pulley {pulley}: bore radius {1e3 * bore_radius:g} mm does "
                                f"not fit (outline is {1e3 * clearance:.3g} mm from the axis)")
    return pr


def _distance_to_outline(p: np.ndarray) -> float:
    """Least distance from the joint axis O to the outline polygon, m."""
    a = p
    b = np.roll(p, -1, axis=0)
    ab = b - a
    t = np.clip(-np.einsum("ij,ij->i", a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    foot = a + t[:, None] * ab
    return float(np.min(np.hypot(foot[:, 0], foot[:, 1])))


def _ccw(p: np.ndarray) -> np.ndarray:
    q = np.roll(p, -1, axis=0)
    area = 0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])
    return p if area > 0 else p[::-1].copy()
