"""A cascade design to validate: the robot, one inner force controller per joint, the outer
PD + gravity gains, the feed-forward terms and optional gravity-compensating pulleys.

Inner controllers are discrete state-space systems e [N] -> u [per mille of k_m i_n] at
the real-time target's rate (200 Hz, appendix C), as written by ``cdhr synth inner
--out`` (key ``discrete``) or synthesised here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np

from ..errors import InputError
from ..params import ParameterError, Robot, load_robot
from ..synthesis.outer import READINGS, PDGravity


class ValidationError(InputError):
    """A design, trajectory or option that cannot be validated (one line, names it)."""


def joint_numbers(robot: Robot) -> list[int]:
    """The robot's joint numbers as the synthesis tools name them: from the joint names
    ``J5``, ``J6`` of the two-link rig (joints 5 and 6 of the prototype), else 1..n."""
    names = list(robot.joint_names)
    if names and all(n.startswith("J") and n[1:].isdigit() for n in names):
        return [int(n[1:]) for n in names]
    return list(range(1, robot.n_joints + 1))


@dataclass(frozen=True, eq=False)
class InnerController:
    """A discrete inner force controller of one joint.

    Attributes
    ----------
    joint : joint number (:func:`joint_numbers`: 5 and 6 on the two-link rig)
    A, B, C, D : discrete state-space matrices (error [N] -> command [per mille])
    dt : sample time [s]
    source : where it came from (file name or "synthesised")
    designed_for : the robot the file says it was designed for ("" if it does not say)
    """

    joint: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    source: str = ""
    designed_for: str = ""

    @classmethod
    def from_statespace(cls, joint: int, sys_: control.StateSpace, source: str = ""
                        ) -> InnerController:
        """From a discrete python-control system (``sys_.dt`` > 0)."""
        if not sys_.dt:
            raise ValidationError(f"inner controller of joint {joint}: expected a discrete "
                                  "system (dt > 0), got a continuous one")
        return cls(joint, *(np.atleast_2d(np.asarray(m, float)) for m in
                            (sys_.A, sys_.B, sys_.C, sys_.D)), float(sys_.dt), source)

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def scaled(self, factor: float) -> InnerController:
        """The same controller with its gain multiplied by ``factor`` (a 'bad design')."""
        return InnerController(self.joint, self.A, self.B, self.C * factor, self.D * factor,
                               self.dt, f"{self.source} x {factor:g}")


@dataclass(frozen=True, eq=False)
class CascadeDesign:
    """Everything the validator runs (Fig. 3.10).

    Attributes
    ----------
    robot : parameter set
    inner : one :class:`InnerController` per joint, in joint order
    outer : PD + gravity gains: K_P [N/rad], K_D [N s/m] in the printed reading of eq. (3.16)
        (``outer_reading="cable"``) or [N m/rad], [N m s/rad] (``"joint"``)
    gravity_compensation : include g(q) in the outer law eq. (3.16)
    friction_feedforward : add the screw-nut friction eq. (2.22) (or the harmonic-drive
        friction eq. (5.1) of a chapter 5 robot) at the reference speed
    velocity_feedforward : add c_m omega for the actuator speed following the joints
    bushing_feedforward : add the sliding-cable friction of eq. (5.13) (the robot's
        ``[bushing_friction]``, passive reading) of each cable at the reference angle and
        sliding velocity J_l(q_d) qdot_d to the force reference (section 6.2)
    bushing_band : tanh width [m/s] of the reference sliding direction in that term, one
        for every cable pair or one per joint (a tuple)
    pulleys : optional joint number -> (theta [rad], torque [N m]) table of the verified
        net torque of a gravity-compensating pulley pair on that joint (in the model as a
        passive component, and subtracted from the outer loop's gravity term)
    rate : controller rate [Hz]
    outer_reading : ``"cable"`` (eq. (3.16) as printed, u = dF) or ``"joint"``
    """

    robot: Robot
    inner: tuple[InnerController, ...]
    outer: PDGravity
    gravity_compensation: bool = True
    friction_feedforward: bool = True
    velocity_feedforward: bool = True
    bushing_feedforward: bool = False
    bushing_band: float | tuple[float, ...] = 5e-4
    pulleys: dict = field(default_factory=dict)
    rate: float = 200.0
    outer_reading: str = "cable"

    def __post_init__(self):
        n = self.robot.n_joints
        if self.outer_reading not in READINGS:
            raise ValidationError(f"outer_reading must be 'cable' or 'joint', got "
                                  f"{self.outer_reading!r}")
        if self.bushing_feedforward and self.robot.bushing_friction is None:
            raise ValidationError(f"design for {self.robot.name}: the sliding-cable "
                                  "feed-forward of eq. (5.13) needs the robot's "
                                  "[bushing_friction] section")
        band = np.atleast_1d(np.asarray(self.bushing_band, float))
        if band.ndim != 1 or band.size not in (1, n) or not np.all(band > 0):
            raise ValidationError(f"bushing_band: expected a width > 0 m/s or {n} of them, "
                                  f"got {self.bushing_band!r}")
        object.__setattr__(self, "bushing_band", float(band[0]) if band.size == 1
                           else tuple(float(b) for b in band))
        joints = [c.joint for c in self.inner]
        expected = joint_numbers(self.robot)
        if sorted(joints) != expected:
            raise ValidationError(f"design for {self.robot.name}: inner controllers for "
                                  f"joints {joints}, expected one for each of {expected}")
        for c in self.inner:
            if abs(c.dt * self.rate - 1.0) > 1e-9:
                raise ValidationError(f"inner controller of joint {c.joint} ({c.source}): "
                                      f"sample time {c.dt:g} s does not match the "
                                      f"{self.rate:g} Hz controller rate")
        if self.outer.K_P.shape != (n, n):
            raise ValidationError(f"outer gains are {self.outer.K_P.shape[0]}x"
                                  f"{self.outer.K_P.shape[0]}, the robot has {n} joints")
        object.__setattr__(self, "inner", tuple(sorted(self.inner, key=lambda c: c.joint)))
        bad = [j for j in self.pulleys if j not in expected]
        if bad:
            raise ValidationError(f"pulleys for joints {bad}: not joints of "
                                  f"{self.robot.name} ({expected})")
        tables = {}
        for j, (theta, torque) in self.pulleys.items():
            theta, torque = np.asarray(theta, float), np.asarray(torque, float)
            if theta.ndim != 1 or theta.shape != torque.shape or theta.size < 4 or \
                    np.any(np.diff(theta) <= 0):
                raise ValidationError(f"pulley table of joint {j}: expected increasing angles "
                                      "and torques of the same length (>= 4)")
            tables[j] = (theta, torque)
        object.__setattr__(self, "pulleys", tables)

    def pulley_tables(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """The pulley tables keyed by 0-based joint index (for the model)."""
        numbers = joint_numbers(self.robot)
        return {numbers.index(j): tab for j, tab in self.pulleys.items()}

    def with_(self, **changes) -> CascadeDesign:
        """A copy with fields replaced (validated again)."""
        from dataclasses import replace

        return replace(self, **changes)


#: B.13 (joint-space reading, see :mod:`cdhr_design.synthesis.outer`)
B13 = (225.0, 21.21)


def synthesised_design(robot: Robot | str = "two_link_rig", *, rate: float = 200.0,
                       method: str = "tustin", kp: float = B13[0], kd: float = B13[1],
                       designs: dict | None = None, synthesis: str = "auto",
                       **kw) -> CascadeDesign:
    """Design every joint's inner loop by H-infinity synthesis (derived weights, reduced
    and discretised; ``synthesis`` is the path of
    :func:`~cdhr_design.synthesis.hinf.hinf_syn`: "auto", "lmi" or "riccati") and use the
    B.13 outer gains; ``designs`` (joint number ->
    :class:`~cdhr_design.synthesis.inner.InnerLoopDesign`) are reused instead of
    synthesised again; other keyword arguments go to :class:`CascadeDesign`."""
    from ..synthesis.export import discretise
    from ..synthesis.inner import design_inner_loop

    robot = load_robot(robot) if isinstance(robot, str) else robot
    inner = []
    for j in joint_numbers(robot):
        d = (designs or {}).get(j) or design_inner_loop(robot, j, robust=False,
                                                           method=synthesis)
        inner.append(InnerController.from_statespace(
            j, discretise(d.reduced, rate, method=method), source=f"synthesised J{j}"))
    return CascadeDesign(robot=robot, inner=tuple(inner),
                         outer=PDGravity.diagonal(kp, kd, robot.n_joints), rate=rate, **kw)


def _read_document(p: Path) -> dict:
    from ..fileio import read_text

    text = read_text(p, ParameterError, "JSON")
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise ParameterError(f"{p}: cannot read as JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"{p}: expected a JSON object (a file written by 'cdhr synth "
                             "inner --out' or 'cdhr synth arm --out')")
    return doc


def _controller_entry(p: Path, entry, robot: Robot, where: str,
                      default_robot: str = "") -> InnerController:
    """One ``{"joint", "discrete": {A, B, C, D, dt_s}}`` entry of a controller file."""
    if not isinstance(entry, dict):
        raise ParameterError(f"{p}: {where} is not a JSON object")
    for key in ("joint", "discrete"):
        if key not in entry:
            raise ParameterError(f"{p}: {where}key {key!r} missing (expected a file written "
                                 "by 'cdhr synth inner --out' or 'cdhr synth arm --out')")
    disc = entry["discrete"]
    if not isinstance(disc, dict):
        raise ParameterError(f"{p}: {where}discrete is not a JSON object")
    for key in ("A", "B", "C", "D", "dt_s"):
        if key not in disc:
            raise ParameterError(f"{p}: {where}discrete.{key} missing")
    joint = entry["joint"]
    designed_for = entry.get("robot", default_robot)
    if not isinstance(designed_for, str):
        raise ParameterError(f"{p}: {where}robot must be a parameter-set name, got "
                             f"{designed_for!r}")
    if isinstance(joint, bool) or not isinstance(joint, int) or \
            joint not in joint_numbers(robot):
        raise ParameterError(f"{p}: {where}joint {joint!r} is not a joint of {robot.name} "
                             f"({', '.join(map(str, joint_numbers(robot)))})")
    try:
        mats = [np.atleast_2d(np.asarray(disc[k], float)) for k in ("A", "B", "C", "D")]
        dt = float(disc["dt_s"])
    except (TypeError, ValueError):
        raise ParameterError(f"{p}: {where}discrete A, B, C, D, dt_s must be numeric") \
            from None
    a, b, c, d = mats
    if a.size == 0:
        a, b, c = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    if a.shape[0] != a.shape[1] or b.shape != (a.shape[0], 1) or \
            c.shape != (1, a.shape[0]) or d.shape != (1, 1):
        raise ParameterError(f"{p}: {where}discrete A {a.shape}, B {b.shape}, C {c.shape}, "
                             f"D {d.shape} do not form a SISO system")
    if not all(np.all(np.isfinite(m)) for m in (a, b, c, d)) or not (np.isfinite(dt) and
                                                                    dt > 0):
        raise ParameterError(f"{p}: {where}discrete matrices must be finite and dt_s > 0")
    return InnerController(joint, a, b, c, d, dt, str(p), designed_for)


def load_inner_controllers(paths, robot: Robot) -> tuple[InnerController, ...]:
    """Inner controllers from ``cdhr synth inner --out`` JSON files (key ``discrete``) or
    a ``cdhr synth arm --out`` file (key ``inner``: one entry per joint).

    Each controller must name a joint of ``robot`` (:func:`joint_numbers`); a joint given
    twice is refused.

    Raises
    ------
    ParameterError
        One line naming the file and what is wrong (unreadable, missing key, wrong joint).
    """
    out: dict[int, InnerController] = {}
    for p in paths:
        p = Path(p)
        doc = _read_document(p)
        if "inner" in doc:
            entries = doc["inner"]
            if not isinstance(entries, list):
                raise ParameterError(f"{p}: 'inner' must be a list of controllers")
            top = doc.get("robot", "")
            ctrls = [_controller_entry(p, e, robot, f"inner[{k}].",
                                       top if isinstance(top, str) else "")
                     for k, e in enumerate(entries)]
        else:
            ctrls = [_controller_entry(p, doc, robot, "")]
        for c in ctrls:
            if c.joint in out:
                raise ParameterError(f"{p}: a second controller for joint {c.joint} "
                                     f"(first: {out[c.joint].source})")
            out[c.joint] = c
    return tuple(out[j] for j in sorted(out))


def load_outer_gains(path, robot: Robot) -> tuple[PDGravity, str] | None:
    """The outer gains and their reading stored in a ``cdhr synth arm --out`` file (key
    ``outer``: ``K_P``, ``K_D`` (n x n), ``reading``), or None if the file has none."""
    p = Path(path)
    doc = _read_document(p)
    outer = doc.get("outer")
    if outer is None:
        return None
    n = robot.n_joints
    try:
        kp = np.asarray(outer["K_P"], float)
        kd = np.asarray(outer["K_D"], float)
        reading = str(outer.get("reading", "cable"))
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"{p}: outer must hold numeric K_P and K_D ({n} x {n})") \
            from None
    if kp.shape != (n, n) or kd.shape != (n, n):
        raise ParameterError(f"{p}: outer K_P {kp.shape}, K_D {kd.shape}; {robot.name} needs "
                             f"{n} x {n}")
    if reading not in READINGS:
        raise ParameterError(f"{p}: outer.reading must be 'cable' or 'joint', got "
                             f"{reading!r}")
    try:
        return PDGravity(kp, kd), reading
    except ValueError as exc:
        raise ParameterError(f"{p}: outer: {exc}") from None


def design_from_files(paths, robot: Robot, *, outer: PDGravity | None = None,
                      outer_reading: str = "cable", **switches) -> CascadeDesign:
    """The cascade of controller files (``cdhr synth inner --out`` per joint or one
    ``cdhr synth arm --out``; directories give their ``*.json``): their inner loops, and
    the outer gains ``outer`` [3.16 units of ``outer_reading``] if given, else those an
    arm-design file stores (with its reading), else B.13 in ``outer_reading``.
    ``switches`` go to :class:`CascadeDesign`.

    Raises
    ------
    ParameterError
        A missing path, a file that is not a controller file, or controllers that do not
        make a design for ``robot`` (one line naming which).
    """
    files = []
    for c in paths:
        path = Path(c)
        if path.is_dir():
            files += sorted(path.glob("*.json"))
        elif path.exists():
            files.append(path)
        else:
            raise ParameterError(f"--controllers {c}: no such file or directory")
    inner = load_inner_controllers(files, robot)
    if outer is None:
        stored = [g for g in (load_outer_gains(f, robot) for f in files) if g is not None]
        outer, outer_reading = stored[0] if stored else \
            (PDGravity.diagonal(*B13, robot.n_joints), outer_reading)
    try:
        return CascadeDesign(robot=robot, inner=inner, outer=outer,
                             outer_reading=outer_reading, **switches)
    except ValueError as exc:
        raise ParameterError(f"--controllers: {exc}") from None
