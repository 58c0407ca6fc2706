"""Antagonistic pulley pairs: splitting a bidirectional torque (section 4.4, [99]).

A pulley-spring unit can only pull, so it applies a torque of one sign. A desired torque
that changes sign is shared by two antagonistic units (Kim et al. [99]):

    tau_1 = lambda tau_d + d_off           (pulley 1, torque towards +theta)
    tau_2 = -(1 - lambda) tau_d + d_off    (pulley 2, torque towards -theta)

so that tau_1 - tau_2 = tau_d, with both sub-profiles positive.

**Reading of the offset (Tables 4.1, 4.3).** The smallest offset keeping both
sub-profiles non-negative is ``max_theta max(-lambda tau_d, (1 - lambda) tau_d)``; the
tabulated offsets are that value raised by 25 %:

    d_off = (1 + 0.25) max_theta max(-lambda tau_d, (1 - lambda) tau_d)

which gives 1.25 x 63.70 = 79.62 N m for the pendulum (Table 4.1: 79.6) and
1.25 x 69.12 = 86.40 N m for the generic torque (Table 4.3: 86.4). With lambda = 0.5
this equals ``1.25 lambda max|tau_d|``, so the two tables cannot tell the readings apart.

**Design frames.** Each pulley is designed with eqs. (4.1)-(4.5), whose spring elongation
grows with the design angle from ``u0`` at the start of the range, and which therefore
give a torque towards decreasing angle. Pulley 2 is designed in the joint frame. Pulley 1
is designed in the frame mirrored about the bisector of the range,
``theta~ = theta_i + theta_f - theta``, and mounted mirrored: its spring has ``u0`` at
``theta_f`` and pushes towards +theta. For the symmetric pendulum torque and lambda = 0.5
both pulleys then have the same shape ("the profile of the two antagonistic pulleys is
symmetric"), and for the generic torque they reproduce the failures of section 4.4.2
(pulley 1: curvature zero at 0.54 rad of its frame; pulley 2: non-regular point at
0.91 rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .spec import DesiredTorque, PulleySpec

__all__ = ["SubProfile", "TorqueSplit", "offset_rule", "split_problem", "split_torque"]

_CHECK_POINTS = 4001


@dataclass(frozen=True)
class SubProfile:
    """The torque one pulley must produce, expressed in that pulley's design frame.

    Parameters
    ----------
    index : int
        Pulley number (1-based).
    direction : int
        Sign of the torque the pulley applies to the joint: +1 (mirrored design frame)
        or -1 (design frame = joint frame).
    base : DesiredTorque
        The desired joint torque tau_d, N m.
    scale : float
        Factor on tau_d (lambda, -(1 - lambda), or +-1 for a single pulley).
    offset : float
        Added torque d_off, N m.
    theta_i, theta_f : float
        Range of motion, rad.
    """

    index: int
    direction: int
    base: DesiredTorque
    scale: float
    offset: float
    theta_i: float
    theta_f: float

    @property
    def mirrored(self) -> bool:
        """Whether the design frame is the mirror image of the joint frame."""
        return self.direction > 0

    def joint_angle(self, theta_design: Any) -> np.ndarray:
        """Joint angle of a design-frame angle, rad (the map is its own inverse)."""
        th = np.asarray(theta_design, dtype=float)
        return self.theta_i + self.theta_f - th if self.mirrored else th

    def design_angle(self, theta_joint: Any) -> np.ndarray:
        """Design-frame angle of a joint angle, rad."""
        return self.joint_angle(theta_joint)

    def __call__(self, theta_design: Any, der: int = 0) -> np.ndarray:
        """Sub-profile (or derivative) at design-frame angles, N m / rad^der."""
        th = self.joint_angle(theta_design)
        sign = (-1.0) ** der if self.mirrored else 1.0
        value = sign * self.scale * self.base(th, der)
        return value + self.offset if der == 0 else value

    def integral(self, theta_design: Any) -> np.ndarray:
        """``int_{theta_i}^{theta} tau_j`` in the design frame, J."""
        th = np.asarray(theta_design, dtype=float)
        prim = self.base.antiderivative
        if self.mirrored:
            part = self.scale * (prim(self.theta_f) - prim(self.theta_i + self.theta_f - th))
        else:
            part = self.scale * (prim(th) - prim(self.theta_i))
        return part + self.offset * (th - self.theta_i)

    def describe(self) -> str:
        """Human-readable formula of the sub-profile."""
        frame = "mirrored frame" if self.mirrored else "joint frame"
        return (f"tau_{self.index} = {self.scale:+g} tau_d {self.offset:+.4g} N m "
                f"(torque {'+' if self.direction > 0 else '-'}theta, {frame})")


@dataclass(frozen=True)
class TorqueSplit:
    """How the desired torque is shared between the pulleys.

    Parameters
    ----------
    antagonistic : bool
        Two antagonistic pulleys (True) or one.
    split_lambda : float
        Splitting coefficient lambda.
    d_off : float
        Offset used, N m (0 for a single pulley).
    d_off_rule : float
        Offset given by :func:`offset_rule`, N m (what Tables 4.1/4.3 list).
    d_off_min : float
        Least offset keeping both sub-profiles non-negative, N m.
    subs : tuple of SubProfile
        One sub-profile per pulley.
    """

    antagonistic: bool
    split_lambda: float
    d_off: float
    d_off_rule: float
    d_off_min: float
    subs: tuple[SubProfile, ...]


def offset_rule(tau_d: Any, split_lambda: float, margin: float = 0.25) -> tuple[float, float]:
    """Torque offset of the antagonistic split (reading of Tables 4.1, 4.3).

    Parameters
    ----------
    tau_d : array_like
        Desired torque sampled densely over the range of motion, N m.
    split_lambda : float
        Splitting coefficient lambda in (0, 1).
    margin : float
        Relative margin above the least admissible offset (0.25 in the tables).

    Returns
    -------
    d_off : float
        ``(1 + margin) * d_min``, N m.
    d_min : float
        ``max(-lambda tau_d, (1 - lambda) tau_d)`` over the samples, N m.

    Examples
    --------
    >>> th = np.linspace(np.pi / 6, 5 * np.pi / 6, 2001)
    >>> round(offset_rule(147.1 * np.cos(th), 0.5)[0], 1)
    79.6
    """
    tau = np.asarray(tau_d, dtype=float)
    d_min = float(np.max(np.maximum(-split_lambda * tau, (1.0 - split_lambda) * tau)))
    return (1.0 + margin) * d_min, d_min


def split_torque(spec: PulleySpec) -> TorqueSplit:
    """Sub-profiles of the pulleys of a spec.

    Parameters
    ----------
    spec : PulleySpec

    Returns
    -------
    TorqueSplit
        ``subs[0]`` is pulley 1 (torque towards +theta), ``subs[1]`` pulley 2.
    """
    th = np.linspace(spec.theta_i, spec.theta_f, _CHECK_POINTS)
    tau = spec.torque(th)
    args = (spec.torque, spec.theta_i, spec.theta_f)
    if not spec.antagonistic:
        direction = 1 if np.mean(tau) > 0 else -1
        sub = SubProfile(1, direction, spec.torque, float(direction), 0.0, *args[1:])
        return TorqueSplit(False, spec.split_lambda, 0.0, 0.0, 0.0, (sub,))
    lam = spec.split_lambda
    rule, d_min = offset_rule(tau, lam, spec.d_off_margin)
    d_off = rule if spec.d_off is None else spec.d_off
    subs = (SubProfile(1, +1, spec.torque, lam, d_off, *args[1:]),
            SubProfile(2, -1, spec.torque, -(1.0 - lam), d_off, *args[1:]))
    return TorqueSplit(True, lam, d_off, rule, d_min, subs)


def split_problem(spec: PulleySpec) -> tuple[str, str] | None:
    """The first torque-dependent inconsistency of a spec, or None.

    Checked over the range of motion: the desired torque is finite; a single pulley's
    torque keeps one sign; each antagonistic sub-profile (``lambda tau_d + d_off`` and
    ``-(1 - lambda) tau_d + d_off``) stays positive; the spring can produce it with a
    moment arm shorter than the insertion length (``r = f / v`` with
    ``v = sqrt(2 k int f + (k u0)^2)``, eq. (4.8)).

    Returns
    -------
    (str, str) or None
        ``(field, message)``: the spec field to change (``"[split] d_off_Nm"``) and a
        one-line message with the numbers (N m, rad, m).
    """
    th = np.linspace(spec.theta_i, spec.theta_f, _CHECK_POINTS)
    tau = spec.torque(th)
    if not np.all(np.isfinite(tau)):
        return "[torque]", "desired torque is not finite over the range of motion"
    if not spec.antagonistic and not (np.all(tau > 0) or np.all(tau < 0)):
        i = int(np.argmax(np.sign(tau[:-1]) != np.sign(tau[1:])))
        return ("[split] antagonistic",
                f"the desired torque changes sign near theta = {th[i]:.3f} rad (range "
                f"{tau.min():.4g} .. {tau.max():.4g} N m); one pulley only pulls one way: "
                "set antagonistic = true")
    split = split_torque(spec)
    for sub in split.subs:
        td = np.linspace(spec.theta_i, spec.theta_f, _CHECK_POINTS)
        f = sub(td)
        if np.min(f) <= 0:
            i = int(np.argmin(f))
            return ("[split] d_off_Nm",
                    f"offset {split.d_off:.4g} N m too small: sub-profile {sub.index} reaches "
                    f"{f[i]:.4g} N m at theta = {float(sub.joint_angle(td[i])):.3f} rad "
                    f"(need d_off > {split.d_off_min:.4g} N m)")
        k, u0, L = spec.stiffness, spec.initial_elongation, spec.insertion_length
        v = np.sqrt(2.0 * k * sub.integral(td) + (k * u0) ** 2)
        r = f / v
        if np.max(r) >= L:
            i = int(np.argmax(r))
            return ("[spring] stiffness_N_m",
                    f"spring too weak for the torque: pulley {sub.index} needs a moment arm "
                    f"of {r[i]:.3g} m >= insertion_length_m = {L:g} m at theta = "
                    f"{float(sub.joint_angle(td[i])):.3f} rad (raise stiffness_N_m or "
                    "initial_elongation_m)")
    return None
