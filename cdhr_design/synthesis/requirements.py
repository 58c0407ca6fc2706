"""Time-domain requirements of the inner force loop (Table 3.1, Table B.2) and their
translation into mixed-sensitivity weights W1, W2, W3 (eq. (3.5); compare B.7-B.10).

Rules (second-order prototype; each documented where applied):

- overshoot s -> damping zeta = -ln s / sqrt(pi^2 + ln^2 s); the resonance peaks of a
  second-order loop with that damping bound S and T:
  S_p = 2 zeta sqrt(2 + 4 zeta^2 + 2 sqrt(1 + 8 zeta^2)) / (sqrt(1 + 8 zeta^2) + 4 zeta^2 - 1),
  T_p = 1 / (2 zeta sqrt(1 - zeta^2));
- W1 = W_S = (1/S_p) (s^2 + sqrt2 w_S s + w_S^2) / ((s + a)(s + eps)) with
  w_S = 1.8 / t_r (rise-time rule), the low-frequency asymptote K_v / s with
  K_v = r0 / e_ss (steady-state error to the ramp r0 t), i.e. a = w_S^2 / (S_p K_v), and
  eps = a / 100 a near-integrator (an exact integrator is unstabilisable in the generalised
  plant).  W1 keeps its K_v / s asymptote down to eps = 1.7e-3 rad/s (time constant 600 s,
  far beyond the 30 s over which the ramp error is verified).  B.7's eps = 1.8e-4 a makes
  the SDP ill-conditioned: the near-optimal Lyapunov variables grow like 1/eps along the
  slow directions and the level found was 1.275 instead of 1.115 (joint 5, measured);
  the direct-path disturbance requirement |S(j w_p)| <= dF_dp / d_p0 is checked on W1;
- W_T = (1/T_p) (s^2/w_1^2 + sqrt2 s/w_1 + 1) / (s^2/w_2^2 + sqrt2 s/w_2 + 1) with w_1 set by
  the sensor-noise requirement |T(j w_s)| <= dF_ds / d_s0 and w_2 giving the
  high-frequency gain ``roll_off_gain``.  Its default is that attenuation itself,
  d_s0 / dF_ds = 100 (w_2 = w_s): B.8's 1000 puts W_T's poles at 2e3 rad/s, where the
  optimal controller wants a pole running off to -2e6 rad/s, and the SDP is then
  bound-limited (level 1.164 instead of 1.115, settling time missed, measured).  The plant's
  own roll-off (relative degree 2 and the current loop) meets the sensor requirement by a
  factor of about 200, which the verification shows; W3 = max(|W_T|, |W_u|) (inner.py);
- W2 = k (s + p_a) / (s + 1000 p_a): the actuator's mechanical pole p_a (B.9/B.10), k = 1/S_p.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from ..errors import InputError
from ..params.io import ParameterError, read_toml


@dataclass(frozen=True)
class Requirements:
    """Inner-loop requirements (Table 3.1) and signal data (Table B.2), SI units.

    Attributes
    ----------
    ramp_error_N : steady-state error to the ramp reference r0 t [N]
    dp_response_N : steady output for the direct-path sinusoid d_p [N]
    ds_response_N : steady output for the sensor sinusoid d_s [N]
    rise_time_s, settling_time_s : step rise time and 2 % settling time [s]
    overshoot : step overshoot [-] (0.15 = 15 %)
    r0_N_s : ramp slope of the reference [N/s]
    dp0_N, wp_rad_s : direct-path disturbance amplitude [N] and frequency [rad/s]
    ds0_N, ws_rad_s : sensor disturbance amplitude [N] and frequency [rad/s]
    """

    ramp_error_N: float = 5.0
    dp_response_N: float = 0.01
    ds_response_N: float = 0.01
    rise_time_s: float = 0.5
    settling_time_s: float = 1.5
    overshoot: float = 0.15
    r0_N_s: float = 300.0
    dp0_N: float = 1.0
    wp_rad_s: float = 0.25
    ds0_N: float = 1.0
    ws_rad_s: float = 628.0

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"requirement {name}: expected a positive number, got "
                                 f"{value!r}")
        if not self.overshoot < 1:
            raise InputError(f"requirement overshoot: expected a fraction below 1, got "
                             f"{self.overshoot}")
        if self.ws_rad_s <= self.wp_rad_s:
            raise InputError("requirements: the sensor disturbance frequency must lie above "
                             "the direct-path one")

    @property
    def damping(self) -> float:
        """Damping ratio of the second-order prototype with this overshoot."""
        ln = np.log(self.overshoot)
        return float(-ln / np.sqrt(np.pi**2 + ln**2))

    @property
    def peaks(self) -> tuple[float, float]:
        """Resonance-peak bounds (S_p, T_p) of the prototype."""
        z = self.damping
        r = np.sqrt(1 + 8 * z * z)
        s_p = 2 * z * np.sqrt(2 + 4 * z * z + 2 * r) / (r + 4 * z * z - 1)
        t_p = 1 / (2 * z * np.sqrt(1 - z * z))
        return float(s_p), float(t_p)


def load_requirements(path: str | Path | None = None) -> Requirements:
    """Read inner-loop requirements from a TOML file (the defaults if ``path`` is None).

    The file holds a ``[requirements]`` table (or the fields at top level) whose keys are
    the :class:`Requirements` fields with their units in the name, SI
    (``rise_time_s = 0.4``); fields left out keep the Table 3.1 defaults.

    Parameters
    ----------
    path : str or Path or None
        TOML file, or None for ``Requirements()``.

    Returns
    -------
    Requirements

    Raises
    ------
    ParameterError
        The file cannot be read, has an unknown field or a bad value (the one-line
        message names the file and the field).

    Examples
    --------
    >>> load_requirements().rise_time_s
    0.5
    """
    if path is None:
        return Requirements()
    doc = read_toml(Path(path))
    table = doc.get("requirements", doc)
    known = set(Requirements.__dataclass_fields__)
    for key, value in table.items():
        if key not in known:
            raise ParameterError(f"{path}: [requirements] {key}: unknown field (known: "
                                 f"{', '.join(sorted(known))})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"{path}: [requirements] {key}: expected a number (SI "
                                 f"unit in the name), got {value!r}")
    try:
        return Requirements(**table)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{path}: [requirements] {exc}") from None


@dataclass(frozen=True, eq=False)
class Weights:
    """Mixed-sensitivity weights of Fig. 3.4."""

    W1: control.TransferFunction
    W2: control.TransferFunction
    W_T: control.TransferFunction
    notes: tuple[str, ...] = ()
    #: requirements the rules could not translate consistently (e.g. a ramp corner above
    #: the bandwidth), each naming the requirement
    conflicts: tuple[str, ...] = ()


def weights(req: Requirements, actuator_pole: float, roll_off_gain: float | None = None,
            near_integrator: float = 1e-2) -> Weights:
    """W1, W2, W_T of the mixed-sensitivity problem eq. (3.5) from the requirements (rules
    in the module docstring; compare eqs. (B.7)-(B.10)).

    Parameters
    ----------
    req : Requirements
    actuator_pole : p_a of the nominal actuator [rad/s]
    roll_off_gain : high-frequency gain of W_T [-]; default d_s0 / dF_ds (module docstring)
    near_integrator : eps / a of W1's low-frequency pole [-]
    """
    if roll_off_gain is None:
        roll_off_gain = req.ds0_N / req.ds_response_N
    s = control.tf("s")
    s_p, t_p = req.peaks
    w_s = 1.8 / req.rise_time_s
    k_v = req.r0_N_s / req.ramp_error_N
    a = w_s**2 / (s_p * k_v)
    eps = near_integrator * a
    w1 = (1 / s_p) * (s**2 + np.sqrt(2) * w_s * s + w_s**2) / ((s + a) * (s + eps))
    notes = [f"zeta = {req.damping:.3f} from the overshoot, S_p = {s_p:.3f}, T_p = {t_p:.3f}",
             f"w_S = 1.8 / t_r = {w_s:.3g} rad/s, K_v = r0 / e = {k_v:.3g} 1/s"]
    need_dp = req.dp0_N / req.dp_response_N
    have_dp = abs(control.frequency_response(w1, [req.wp_rad_s]).complex.ravel()[0])
    notes.append(f"|W1(j w_p)| = {have_dp:.3g} (needs >= {need_dp:.3g} for d_p)")
    conflicts = []
    if a >= w_s / 2:
        conflicts.append(f"rise_time_s / ramp_error_N: the ramp corner a = {a:.3g} rad/s is not "
                         f"below the bandwidth w_S = 1.8 / t_r = {w_s:.3g} rad/s, so W1 loses "
                         "its K_v / s asymptote")
    if have_dp < need_dp:
        conflicts.append(f"dp_response_N: |W1(j w_p)| = {have_dp:.3g} < d_p0 / dF_dp = "
                         f"{need_dp:.3g}, the weight does not impose the direct-path "
                         "disturbance requirement")
    need_ds = req.ds0_N / req.ds_response_N
    w_1 = req.ws_rad_s * np.sqrt(1 / (t_p * need_ds))
    w_2 = w_1 * np.sqrt(roll_off_gain * t_p)
    w_t = (1 / t_p) * (s**2 / w_1**2 + np.sqrt(2) * s / w_1 + 1) / (
        s**2 / w_2**2 + np.sqrt(2) * s / w_2 + 1)
    notes.append(f"W_T corners {w_1:.3g}, {w_2:.3g} rad/s (|T(j w_s)| <= {1 / need_ds:.3g})")
    w2 = (1 / s_p) * (s + actuator_pole) / (s + 1000 * actuator_pole)
    return Weights(W1=w1, W2=w2, W_T=w_t, notes=tuple(notes), conflicts=tuple(conflicts))


def paper_weights(joint: int) -> Weights:
    """The weights of eqs. (B.7)-(B.10) as printed (W3 of eq. (B.8) taken as W_T), for
    joint 5 or 6 of the prototype.

    Raises
    ------
    InputError
        For a joint the appendix gives no weights for.
    """
    if joint not in (5, 6):
        raise InputError(f"paper weights eqs. (B.7)-(B.10) exist for joints 5 and 6, not {joint!r}")
    s = control.tf("s")
    w1 = 0.69 * (s**2 + 4.99 * s + 12.47) / ((s + 0.14) * (s + 2.5e-5))
    w3 = 1000 * (s**2 + 83.34 * s + 3473) / (s**2 + 2802 * s + 3.92e6)
    pa = {5: 0.682, 6: 0.658}[joint]
    w2 = 0.67 * (s + pa) / (s + 1000 * pa)
    return Weights(W1=w1, W2=w2, W_T=w3, notes=("B.7-B.10 as printed",))
