"""Verification of an inner force loop against Table 3.1 on a plant: the step figures,
the ramp error, the steady responses to the two disturbances (:func:`verify`), and the
worst case of each over the cable-parameter box (:func:`verify_robust`).

Each requirement is a :class:`~cdhr_design.results.Check` with ``sense="<="`` and no
slack: a figure passes when it is finite and at most its requirement.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import Robot
from ..results import Check, Result, Status
from .lti import ramp_response_matrices, siso_matrices, step_response_matrices
from .plant import joint_plants
from .requirements import Requirements
from .uncertainty import parameter_box

__all__ = ["TABLE_3_1_LINES", "RobustVerification", "Verification", "step_metrics", "verify",
           "verify_robust"]

#: The Table 3.1 lines in the order of :func:`verify` (name as printed).
TABLE_3_1_LINES = ("e_dFc (ramp)", "dFc_dp", "dFc_ds", "t_r", "t_s,2%", "overshoot")


def _rows(checks, width: int, indent: str = "") -> list[str]:
    return [f"{indent}{c.name:{width}s} {c.required:10.4g} {c.achieved:10.4g} {c.unit:>5s}  "
            f"{'yes' if c.passed else 'NO'}" for c in checks]


@dataclass(frozen=True, eq=False)
class Verification(Result):
    """Closed-loop figures of a controller on a plant (Table B.3 layout).

    Attributes
    ----------
    checks : tuple of Check
        One per Table 3.1 line (:data:`TABLE_3_1_LINES`), in the units of the table (N,
        s, %); empty when the loop is unstable.
    stable : bool
        The closed loop is stable.
    """

    checks: tuple[Check, ...]
    stable: bool

    @property
    def status(self) -> Status:
        """``PASSED`` when the loop is stable and every line met, else ``FAILED``."""
        ok = self.stable and all(c.passed for c in self.checks)
        return Status.PASSED if ok else Status.FAILED

    @property
    def passed(self) -> bool:
        """All requirements met and the loop stable."""
        return self.status.ok

    def table(self) -> str:
        """Printed like Table B.3, with the requirement beside each figure."""
        rows = [f"{'':18s} {'Required':>10s} {'Achieved':>10s} {'Unit':>5s}  pass"]
        rows += _rows(self.checks, 18)
        rows.append(f"closed loop stable: {'yes' if self.stable else 'NO'}")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """``{name: {required, achieved, unit, sense, pass}}`` (NaN and infinities as
        ``None``)."""
        return {c.name: c.to_dict() for c in self.checks}


@dataclass(frozen=True, eq=False)
class RobustVerification(Result):
    """Table 3.1 figures over the cable-parameter box: worst case of each line.

    Attributes
    ----------
    samples : int
        Parameter sets checked.
    stable : int
        Of them, the number with a stable loop.
    worst : tuple of Check
        Per Table 3.1 line, the worst figure over the stable loops (NaN if one could not be
        computed).
    """

    samples: int
    stable: int
    worst: tuple[Check, ...]

    @property
    def status(self) -> Status:
        """``PASSED`` when every sampled loop is stable and every worst case met."""
        ok = self.stable == self.samples and all(c.passed for c in self.worst)
        return Status.PASSED if ok else Status.FAILED

    @property
    def passed(self) -> bool:
        """Every sampled plant stable and every worst-case figure within its requirement."""
        return self.status.ok

    def table(self) -> str:
        """Worst case over the box, one line per requirement."""
        rows = [f"worst case over {self.samples} cable parameter sets (Table A.2 box), "
                f"{self.stable} stable"]
        rows += _rows(self.worst, 16, indent="  ")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """``{samples, stable, worst: {name: {required, achieved, unit, sense, pass}}}``."""
        return {"samples": self.samples, "stable": self.stable,
                "worst": {c.name: c.to_dict() for c in self.worst}}


def step_metrics(system, t_final: float, settle: float = 0.02,
                 points: int = 20001) -> tuple[float, float, float]:
    """Rise time 10-90 % [s], settling time to +-``settle`` of the final value [s] and
    overshoot [%] of the unit-step response of a stable SISO ``system``.

    The final value is the DC gain; crossing times are interpolated linearly between the
    ``points`` samples on [0, t_final].  A response that never reaches 90 % of its final
    value (or a final value of zero) has infinite rise and settling times; one still
    outside the band at ``t_final`` has an infinite settling time.
    """
    return _step_metrics(siso_matrices(system), t_final, settle, points)


def _dc_gain(a, b, c, d) -> float:
    """-C A^-1 B + D of a SISO system (inf where A is singular)."""
    if a.shape[0] == 0:
        return float(d[0, 0])
    try:
        return float((d - c @ np.linalg.solve(a, b))[0, 0])
    except np.linalg.LinAlgError:
        return float("inf")


def _step_metrics(mats, t_final: float, settle: float, points: int):
    """:func:`step_metrics` of the SISO system ``mats = (A, B, C, D)``."""
    t = np.linspace(0.0, t_final, points)
    y = np.ravel(step_response_matrices(*mats, t))
    y_f = _dc_gain(*mats)
    if not np.isfinite(y_f) or abs(y_f) < 1e-12:
        return float("inf"), float("inf"), float("inf")
    z = y / y_f

    def first_crossing(level):
        idx = np.nonzero(z >= level)[0]
        if idx.size == 0:
            return float("inf")
        i = int(idx[0])
        if i == 0:
            return float(t[0])
        return float(t[i - 1] + (level - z[i - 1]) / (z[i] - z[i - 1]) * (t[i] - t[i - 1]))

    t90 = first_crossing(0.9)
    rise = t90 - first_crossing(0.1) if np.isfinite(t90) else float("inf")
    outside = np.nonzero(np.abs(z - 1.0) > settle)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == points - 1:
        settling = float("inf")
    else:
        i = int(outside[-1])
        e0, e1 = abs(z[i] - 1.0) - settle, abs(z[i + 1] - 1.0) - settle
        settling = float(t[i] + e0 / (e0 - e1) * (t[i + 1] - t[i]))
    overshoot = max(0.0, 100.0 * (float(z.max()) - 1.0))
    return float(rise), settling, overshoot


def _loops(controller, plant):
    """The complementary sensitivity T = L / (1 + L) and the sensitivity S = 1 / (1 + L)
    of the loop L = plant x controller, as (A, B, C, D) arrays: python-control's
    ``series`` and ``feedback`` formulas (state ``[x_controller; x_plant]``), without
    building its system objects (the optimiser of :mod:`.arm` verifies thousands of
    loops)."""
    ak, bk, ck, dk = siso_matrices(controller)
    ag, bg, cg, dg = siso_matrices(plant)
    nk, ng = ak.shape[0], ag.shape[0]
    a1 = np.block([[ak, np.zeros((nk, ng))], [bg @ ck, ag]])
    b1 = np.concatenate((bk, bg @ dk), axis=0)
    c1 = np.concatenate((dg @ ck, cg), axis=1)
    d1 = dg @ dk
    f = np.eye(1) + d1
    if abs(f[0, 0]) < 1e-14:
        raise ValueError("1 + L(inf) is singular: the loop has no proper closed loop")
    e = np.linalg.solve(f, np.eye(1))
    t1 = np.eye(1) - d1 @ e
    t2 = np.eye(1) - e @ d1
    t_cl = (a1 - b1 @ e @ c1, b1 @ t2, t1 @ c1, d1 @ t2)
    e_c = np.linalg.solve(f, c1)
    s_cl = (a1 - b1 @ e_c, b1 @ t2, -e_c, t2)
    return t_cl, s_cl


def _gain_at(mats, w: float) -> float:
    """|G(j w)| of the SISO system ``mats`` [its units]."""
    a, b, c, d = mats
    if a.shape[0] == 0:
        return float(abs(d[0, 0]))
    x = np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b)
    return float(abs((c @ x + d)[0, 0]))


def verify(controller, plant, req: Requirements, horizon: float = 30.0,
           points: int = 20001) -> Verification:
    """Check Table 3.1 on the loop ``plant`` (command -> dF) with ``controller``
    (error -> command): step (rise 10-90 %, 2 % settling, overshoot; :func:`step_metrics`
    on ``points`` samples), ramp error after ``horizon`` seconds [N], steady responses to
    d_p (direct path) and d_s (sensor) [N].

    The closed loops are formed as arrays (:func:`_loops`: python-control's formulas,
    equal to its ``feedback(series(...))`` to round-off, tested)."""
    t_cl, s_cl = _loops(controller, plant)
    stable = bool(np.all(np.real(np.linalg.eigvals(t_cl[0])) < 0))
    if not stable:
        return Verification(checks=(), stable=False)
    rise, settling, overshoot = _step_metrics(t_cl, max(20 * req.settling_time_s, 10.0),
                                              0.02, points)
    ramp_err = float(np.abs(ramp_response_matrices(*s_cl, horizon, req.r0_N_s)[0]))
    dp = req.dp0_N * _gain_at(s_cl, req.wp_rad_s)
    ds = req.ds0_N * _gain_at(t_cl, req.ws_rad_s)
    achieved = (ramp_err, dp, ds, rise, settling, overshoot)
    required = (req.ramp_error_N, req.dp_response_N, req.ds_response_N, req.rise_time_s,
                req.settling_time_s, 100 * req.overshoot)
    checks = tuple(Check(name, r, a, unit, sense="<=") for name, r, a, unit in zip(
        TABLE_3_1_LINES, required, achieved, ("N", "N", "N", "s", "s", "%"), strict=True))
    return Verification(checks=checks, stable=True)


def verify_robust(controller, robot: Robot | str, joint: int, req: Requirements,
                  n_random: int = 0) -> RobustVerification:
    """:func:`verify` on the real plant of every parameter set of the cable-parameter box
    (16 corners and the centre, plus ``n_random`` interior points): the number of stable
    loops and the worst figure of each Table 3.1 line."""
    box = parameter_box(robot, n_random=n_random)
    results = [verify(controller, joint_plants(r, joint).loop, req) for r in box]
    stable = [v for v in results if v.stable]
    worst = []
    if stable:
        for i, c in enumerate(stable[0].checks):
            vals = [v.checks[i].achieved for v in stable]
            val = float(np.nanmax(vals)) if not np.any(np.isnan(vals)) else float("nan")
            worst.append(Check(c.name, c.required, val, c.unit, sense=c.sense,
                               slack=c.slack))
    return RobustVerification(samples=len(box), stable=len(stable), worst=tuple(worst))
