"""Sampling of a Monte-Carlo robustness sweep: the parameter box or the fit covariance,
drawn into light :class:`Sample` records and applied to the robot.

A :class:`Sample` is a small picklable record of the perturbed parameter values (keys
``"group.field"`` or ``"group.field[i]"`` of the :class:`~cdhr_design.params.Robot`
dataclasses), applied to the base robot with :func:`dataclasses.replace` in the worker, so
only a few hundred bytes travel per sample.  Sources:

- ``"table_a2"`` (default): the four-element cable parameters K1, c2, K3, c3 of Table A.2,
  each drawn **uniformly** within value +- uncertainty.  The table gives a value and a +-
  bound and nothing about the shape inside; the uniform law is the least-informative
  reading of such a bound (maximum entropy on the interval) and keeps every sample
  physical.  This is the box of :func:`cdhr_design.synthesis.uncertainty.parameter_box`,
  sampled at random.
- a :class:`~cdhr_design.identification.fit.FitResult`: a multivariate normal with the
  fit's estimates and covariance, mapped onto the robot's parameters as
  :func:`~cdhr_design.identification.export.to_params` maps them (cable ->
  ``cable_material``, harmonic -> ``harmonic_friction`` on every joint, bushing ->
  ``bushing_friction`` column per cable).  Values of fields the schema declares positive
  are clipped to a floor of ``1e-6 |estimate|`` (the clipped keys are listed in the
  sample); the samples apply to :func:`nominal_robot` (the robot with the identified
  values).
- ``"none"``: only the ``spreads``.

``spreads`` adds independent uniform relative perturbations of other parameter groups,
e.g. :data:`EXTRA_SPREADS` (motor resistance and torque constant, link masses, +-5 %: an
*assumed* manufacturing tolerance, not a dissertation figure).  They are off by default.

Sample i draws from its own generator ``SeedSequence(seed).spawn(n)[i]`` (the spawn key is
(i,), independent of n), so sample i is the same whatever the executor, the order, the
number of workers or of samples.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from ...errors import InputError
from ...params import Robot, load_robot
from ...params.schema import numeric_fields

__all__ = ["CABLE_NAMES", "EXTRA_SPREADS", "Sample", "apply_sample", "describe_source",
           "draw_samples", "nominal_robot", "sample_robots"]

#: Optional extra parameter groups, relative half-width of a uniform perturbation [-].
#: An assumed +-5 % manufacturing tolerance (not from the dissertation): replace by the
#: datasheet tolerances of the actual parts.
EXTRA_SPREADS: dict[str, float] = {"motor.resistance": 0.05, "motor.torque_constant": 0.05,
                                   "links.mass": 0.05}

#: Four-element cable parameters of Table A.2.
CABLE_NAMES = ("K1", "c2", "K3", "c3")

_KEY = re.compile(r"^([A-Za-z_]\w*)\.([A-Za-z_]\w*)(?:\[(\d+)\])?$")
_POSITIVE_FLOOR = 1e-6


@dataclass(frozen=True)
class Sample:
    """One perturbed parameter set: what a worker needs to rebuild the plant.

    Attributes
    ----------
    index : position of the sample in the sweep (its generator is spawn child ``index``)
    values : ``(key, value)`` pairs; key ``"group.field"`` (a scalar, or an array field
        set element-wise from a tuple, or broadcast from a float) or
        ``"group.field[i]"`` (element i); values in SI units like the field
    clipped : keys whose normal draw fell below zero and were clipped (FitResult source)
    """

    index: int
    values: tuple[tuple[str, float | tuple[float, ...]], ...]
    clipped: tuple[str, ...] = ()

    @property
    def params(self) -> dict[str, float | tuple[float, ...]]:
        """The values as a dict (SI units)."""
        return dict(self.values)


def _robot(robot: Robot | str) -> Robot:
    return load_robot(robot) if isinstance(robot, str) else robot


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed: expected a non-negative integer, got {seed!r}")
    return int(seed)


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n <= 0:
        raise InputError(f"n: expected a positive number of samples, got {n!r}")
    return int(n)


def _parse_key(key: str) -> tuple[str, str, int | None]:
    m = _KEY.match(key)
    if m is None:
        raise InputError(f"parameter key {key!r}: expected 'group.field' or 'group.field[i]'")
    return m.group(1), m.group(2), None if m.group(3) is None else int(m.group(3))


def _field_sign(obj, name: str) -> str:
    for f in numeric_fields(type(obj)):
        if f.name == name:
            return f.metadata.get("sign", "any")
    raise InputError(f"{type(obj).__name__} has no numeric parameter {name!r}")


def _group(robot: Robot, group: str, key: str):
    if group not in {f.name for f in fields(Robot)}:
        raise InputError(f"parameter key {key!r}: the robot has no group {group!r}")
    obj = getattr(robot, group)
    if obj is None:
        raise InputError(f"parameter key {key!r}: robot {robot.name!r} has no [{group}] "
                         "section (apply a FitResult's samples to nominal_robot(robot, fit))")
    if not hasattr(obj, "__dataclass_fields__"):
        raise InputError(f"parameter key {key!r}: {group!r} is not a parameter group")
    return obj


def _fit_keys(fit) -> list[str]:
    """Robot parameter keys of a FitResult's parameters (the mapping of ``to_params``)."""
    if fit.kind == "cable":
        return [f"cable_material.{n}" for n in fit.names]
    if fit.kind == "harmonic":
        return [f"harmonic_friction.{n}" for n in fit.names]
    if fit.kind == "bushing":
        keys = []
        for n in fit.names:
            m = re.match(r"^cable([12])\.(\w+)$", n)
            if m is None:
                raise InputError(f"source: bushing fit parameter {n!r} is not 'cableK.name'")
            keys.append(f"bushing_friction.{m.group(2)}[{int(m.group(1)) - 1}]")
        return keys
    raise InputError(f"source: no parameter mapping for a {fit.kind!r} fit "
                     "(cable, harmonic or bushing)")


def _is_fit(source) -> bool:
    return all(hasattr(source, a) for a in ("covariance", "values", "names", "kind"))


def nominal_robot(robot: Robot | str, source=None) -> Robot:
    """The robot the samples of ``source`` perturb: ``robot`` itself, or for a
    :class:`~cdhr_design.identification.fit.FitResult` the robot with the identified values
    (its ``to_params``: the cable material, or the harmonic / bushing friction section).

    Parameters
    ----------
    robot : parameter set or the name of a built-in one
    source : ``None``/``"table_a2"``/``"none"``, or a FitResult
    """
    robot = _robot(robot)
    if source is None or isinstance(source, str):
        return robot
    if not _is_fit(source):
        raise InputError(f"source: expected 'table_a2', 'none' or a FitResult, got "
                         f"{type(source).__name__}")
    from ...params import CableMaterial

    out = source.to_params(robot if source.kind != "cable" else robot.cable_material)
    return replace(robot, cable_material=out) if isinstance(out, CableMaterial) else out


def _cable_box(robot: Robot) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The box of the cable material: Table A.2's value +- uncertainty of K1..c3 and,
    when the set carries an interval of the structural damping time tau_d, that
    interval."""
    mat = robot.cable_material
    keys = [f"cable_material.{n}" for n in CABLE_NAMES]
    centre = [float(getattr(mat, n)) for n in CABLE_NAMES]
    half = [float(getattr(mat, f"{n}_uncertainty")) for n in CABLE_NAMES]
    lo, hi = mat.damping_interval
    if hi > lo:
        keys.append("cable_material.damping_time")
        centre.append(0.5 * (lo + hi))
        half.append(0.5 * (hi - lo))
    return keys, np.array(centre), np.array(half)


def _spread_plan(robot: Robot, spreads: dict[str, float] | None):
    plan = []
    for key in sorted(spreads or {}):
        rel = spreads[key]
        if not (isinstance(rel, int | float) and 0 < rel < 1):
            raise InputError(f"spreads: {key!r} needs a relative half-width in (0, 1), "
                             f"got {rel!r}")
        group, name, idx = _parse_key(key)
        obj = _group(robot, group, key)
        _field_sign(obj, name)
        nominal = getattr(obj, name)
        if nominal is None:
            raise InputError(f"spreads: {key!r} is not set in robot {robot.name!r}")
        nominal = np.asarray(nominal, dtype=float)
        if idx is not None:
            nominal = nominal.ravel()[idx]
        plan.append((key, nominal, float(rel)))
    return plan


def draw_samples(robot: Robot | str, n: int, seed: int = 0, *, source=None,
                 spreads: dict[str, float] | None = None) -> list[Sample]:
    """Draw ``n`` parameter samples of ``robot`` from its uncertainty.

    Parameters
    ----------
    robot : parameter set or the name of a built-in one
    n : number of samples (> 0)
    seed : root seed (non-negative integer); sample i uses ``SeedSequence(seed).spawn(n)[i]``
    source : ``None`` or ``"table_a2"`` -- K1, c2, K3, c3 uniform within Table A.2's
        value +- uncertainty [N, N s], and the cable damping time tau_d uniform over the
        interval of the parameter set [s] (``[material] damping_time_min_s`` ..
        ``damping_time_max_s``) when it gives one; a FitResult -- normal with its
        covariance, clipped
        to positive values where the field is positive; ``"none"`` -- spreads only
    spreads : ``{"group.field": relative half-width [-]}``, independent uniform relative
        perturbations of each element (e.g. :data:`EXTRA_SPREADS`), drawn after the
        source's values

    Returns
    -------
    list of :class:`Sample`, apply with :func:`apply_sample` to :func:`nominal_robot`.

    Raises
    ------
    InputError
        Bad ``n``, ``seed``, ``source`` or ``spreads``, or nothing uncertain to sample.
    """
    n, seed = _check_n(n), _check_seed(seed)
    base = nominal_robot(robot, source)
    plan = _spread_plan(base, spreads)
    kind = "table_a2" if source is None else source
    box = kind == "table_a2" if isinstance(kind, str) else False
    fit_keys: list[str] = []
    if isinstance(kind, str):
        if kind not in ("table_a2", "none"):
            raise InputError(f"source: expected 'table_a2', 'none' or a FitResult, "
                             f"got {kind!r}")
        if box:
            keys, centre, half = _cable_box(base)
            if not np.any(half > 0):
                raise InputError(f"source: cable material {base.cable_material.name!r} of "
                                 f"robot {base.name!r} has no uncertainty (K1..c3 "
                                 "_uncertainty all zero, no tau_d interval); give spreads "
                                 "or a FitResult")
        elif not plan:
            raise InputError("source: 'none' with no spreads leaves nothing to sample")
    else:
        fit_keys = _fit_keys(source)
        mean = np.asarray(source.values, dtype=float)
        cov = np.asarray(source.covariance, dtype=float)
        if cov.shape != (mean.size, mean.size) or not np.all(np.isfinite(cov)):
            raise InputError(f"source: covariance of shape {cov.shape} for {mean.size} "
                             "parameters, or not finite")
        w, v = np.linalg.eigh(0.5 * (cov + cov.T))
        if w.min() < -1e-9 * max(w.max(), 0.0):
            raise InputError("source: the fit covariance is not positive semidefinite")
        factor = v * np.sqrt(np.clip(w, 0.0, None))[None, :]
        positive = []
        for key in fit_keys:
            group, name, _ = _parse_key(key)
            positive.append(_field_sign(_group(base, group, key), name) == "positive")
        floor = _POSITIVE_FLOOR * np.abs(mean)
    samples = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        values: list[tuple[str, Any]] = []
        clipped: list[str] = []
        if box:
            x = centre + half * rng.uniform(-1.0, 1.0, centre.size)
            values += [(k, float(v)) for k, v in zip(keys, x, strict=True)]
        elif fit_keys:
            x = mean + factor @ rng.standard_normal(mean.size)
            for j, key in enumerate(fit_keys):
                if positive[j] and x[j] < floor[j]:
                    x[j] = floor[j]
                    clipped.append(key)
            values += [(k, float(v)) for k, v in zip(fit_keys, x, strict=True)]
        for key, nominal, rel in plan:
            pert = nominal * (1.0 + rel * rng.uniform(-1.0, 1.0, nominal.shape))
            values.append((key, float(pert) if pert.ndim == 0 else
                           tuple(float(v) for v in pert.ravel())))
        samples.append(Sample(index=i, values=tuple(values), clipped=tuple(clipped)))
    return samples


def apply_sample(robot: Robot | str, sample: Sample) -> Robot:
    """``robot`` with the parameter values of ``sample`` (:func:`dataclasses.replace`;
    the base robot is not modified).

    Raises
    ------
    InputError
        A key names a group or field the robot does not have.
    """
    robot = _robot(robot)
    edits: dict[str, dict[str, Any]] = {}
    for key, value in sample.values:
        group, name, idx = _parse_key(key)
        obj = _group(robot, group, key)
        _field_sign(obj, name)
        kw = edits.setdefault(group, {})
        current = kw.get(name, getattr(obj, name))
        if idx is None and np.ndim(current) == 0 and np.ndim(value) == 0:
            kw[name] = float(value)
            continue
        if current is None:
            raise InputError(f"parameter key {key!r}: not set in robot {robot.name!r}")
        arr = np.array(current, dtype=float)        # a copy
        if idx is not None:
            arr.ravel()[idx] = float(value)
        elif np.ndim(value) == 0:
            arr[...] = float(value)
        else:
            arr = np.asarray(value, dtype=float).reshape(arr.shape)
        kw[name] = arr
    for group, kw in edits.items():
        robot = replace(robot, **{group: replace(getattr(robot, group), **kw)})
    return robot


def sample_robots(robot: Robot | str, n: int, seed: int = 0, *, source=None,
                  spreads: dict[str, float] | None = None) -> list[Robot]:
    """The ``n`` perturbed robots of :func:`draw_samples` (see there for the arguments):
    convenient for a few samples; a sweep sends the light :class:`Sample` records
    instead."""
    base = nominal_robot(robot, source)
    return [apply_sample(base, s)
            for s in draw_samples(robot, n, seed, source=source, spreads=spreads)]


def describe_source(source=None, spreads: dict[str, float] | None = None) -> str:
    """One phrase naming what the samples of ``source`` and ``spreads`` (as
    :func:`draw_samples` takes them) are drawn from, e.g. ``"Table A.2 cable box,
    uniform"``."""
    if source is None or source == "table_a2":
        text = "Table A.2 cable box, uniform"
    elif isinstance(source, str):
        text = "no source"
    else:
        text = f"{source.kind} fit covariance, normal"
    if spreads:
        text += " + " + ", ".join(f"{k} +-{100 * v:g} %" for k, v in sorted(spreads.items()))
    return text
