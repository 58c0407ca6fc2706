"""What the hardware adds to the ideal loop: sensor and actuator imperfections.

Each effect is on by default and can be switched off, so that a design can be checked
against the ideal loop and against the rig (appendices A.2-A.4, C):

- **actuator limits** (Table A.4): the driver limits the current to i_max (the torque
  command is clipped at k_m i_max) and its output to the supply voltage V_max (in the
  actuator model, with anti-windup: ``ModelOptions.voltage_limit``);
- **force sensors** (A.2, Table A.3): each cable tension is converted to the sensor
  voltage with its calibration gain [N/V] and offset [N], read by a 16-bit ADC over
  +-10 V (the FPGA's analogue input), with white noise on the voltage, and clipped to the
  sensor's range [0, F_max]; the FPGA converts back with the nominal calibration.  The
  noise level is not given by the spec: 0.5 N rms per cable is assumed (the inner-loop
  design takes a 1 N sensor disturbance, Table B.2);
- **encoders** (A.3): the joint angle is quantised to 18 bits (2.4e-5 rad); the joint
  velocity is estimated as the backward difference of the quantised angle over the
  control period (the microcontroller's filtered 16.7 kHz estimate averaged to 200 Hz,
  appendix C).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..params import Robot


@dataclass(frozen=True)
class HardwareModel:
    """Switchable hardware effects (all on by default).

    Attributes
    ----------
    current_limit, voltage_limit : bool
        Driver current (torque-command clip at k_m i_max) and voltage (V_max) limits.
    force_noise_N : float
        Force-sensor noise, rms per cable [N] (0 switches it off).
    force_adc : bool
        Sensor voltage quantised by a 16-bit ADC over +-10 V.
    force_range : bool
        Measured tension clipped to [0, F_max] of Table A.3.
    encoder_bits : int or None
        Encoder resolution (18 bits, appendix A.3); None: exact angles and velocities.
    encoder_rounding : bool
        Round the angles to the encoder step (default); False keeps the sampled angles
        exact but the velocity still the backward difference of the samples (for
        linearisation: rounding has no derivative).
    seed : int
        Seed of the sensor noise.
    """

    current_limit: bool = True
    voltage_limit: bool = True
    force_noise_N: float = 0.5
    force_adc: bool = True
    force_range: bool = True
    encoder_bits: int | None = 18
    encoder_rounding: bool = True
    seed: int = 0

    @classmethod
    def ideal(cls) -> HardwareModel:
        """No limits, exact sensors."""
        return cls(current_limit=False, voltage_limit=False, force_noise_N=0.0,
                   force_adc=False, force_range=False, encoder_bits=None)

    def describe(self) -> str:
        """One line naming the effects that are on."""
        on = [name for name, flag in (("current limit", self.current_limit),
                                      ("voltage limit", self.voltage_limit),
                                      (f"force noise {self.force_noise_N:g} N rms",
                                       self.force_noise_N > 0),
                                      ("16-bit force ADC", self.force_adc),
                                      ("force range", self.force_range),
                                      (f"{self.encoder_bits}-bit encoders"
                                       + ("" if self.encoder_rounding else
                                          " (not rounded)"),
                                       self.encoder_bits is not None)) if flag]
        return ", ".join(on) if on else "ideal hardware"


class Sensors:
    """The measurement chain of one run, as CasADi expressions (so that the whole control
    step can be one Function) plus the noise sequence and numeric wrappers."""

    ADC_BITS = 16
    ADC_RANGE_V = 10.0

    def __init__(self, hw: HardwareModel, robot: Robot, dt: float):
        self.hw, self.dt = hw, dt
        self.n = n = robot.n_joints
        fs = robot.force_sensors
        if fs is not None:
            self.gain = np.asarray(fs.gain, float).reshape(n, 2)
            self.offset = np.asarray(fs.offset, float).reshape(n, 2)
            self.fmax = np.asarray(fs.force_max, float).reshape(n, 2)
        else:                       # no sensor data: a generic 1000 N/V sensor, no offset
            self.gain = np.full((n, 2), 1000.0)
            self.offset = np.zeros((n, 2))
            self.fmax = np.full((n, 2), np.inf)
        self.q_step = None if hw.encoder_bits is None else 2 * np.pi / 2**hw.encoder_bits
        F1, F2, w = (ca.SX.sym(k, n) for k in ("F1", "F2", "w1"))
        w2 = ca.SX.sym("w2", n)
        self._forces_fn = ca.Function("forces", [F1, F2, w, w2],
                                      list(self.force_expr(F1, F2, w, w2)))
        q, qd, qp, started = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qp", n), \
            ca.SX.sym("started")
        self._joints_fn = ca.Function("joints", [q, qd, qp, started],
                                      list(self.joint_expr(q, qd, qp, started)))
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence and the velocity estimator."""
        self.rng = np.random.default_rng(self.hw.seed)
        self._q_prev = None

    def noise(self, steps: int) -> np.ndarray:
        """The next ``steps`` samples of force noise [N], (steps, n, 2) (cable 1, 2);
        drawing them at once or sample by sample gives the same sequence."""
        if self.hw.force_noise_N > 0:
            return self.rng.normal(0.0, self.hw.force_noise_N, (steps, self.n, 2))
        return np.zeros((steps, self.n, 2))

    def force_expr(self, F1, F2, w1, w2):
        """Measured tensions [N] of cables 1 and 2 from the true ones and the noise [N]
        (CasADi expressions)."""
        out = []
        for c, (F, w) in enumerate(((F1, w1), (F2, w2))):
            g, o = ca.DM(self.gain[:, c]), ca.DM(self.offset[:, c])
            f = F
            if self.hw.force_adc or self.hw.force_noise_N > 0:
                volts = (F - o) / g
                if self.hw.force_noise_N > 0:
                    volts = volts + w / g
                if self.hw.force_adc:
                    lsb = 2 * self.ADC_RANGE_V / 2**self.ADC_BITS
                    volts = ca.fmin(ca.fmax(ca.floor(volts / lsb + 0.5) * lsb,
                                            -self.ADC_RANGE_V), self.ADC_RANGE_V)
                f = volts * g + o
            if self.hw.force_range:
                fmax = np.where(np.isfinite(self.fmax[:, c]), self.fmax[:, c], 1e300)
                f = ca.fmin(ca.fmax(f, 0.0), ca.DM(fmax))
            out.append(f)
        return out[0], out[1]

    def joint_expr(self, q, qdot, q_prev, started):
        """Measured joint angles [rad] and velocity estimate [rad/s] from the true angles
        and velocities, the previous measured angles and whether there was a previous
        sample (1) or not (0) (CasADi expressions)."""
        if self.q_step is None:
            return q, qdot
        qq = ca.floor(q / self.q_step + 0.5) * self.q_step if self.hw.encoder_rounding else q
        return qq, started * (qq - q_prev) / self.dt

    def forces(self, F1: np.ndarray, F2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured tensions [N] of cables 1 and 2 of every joint (numeric, draws noise)."""
        w = self.noise(1)[0]
        out = self._forces_fn(F1, F2, w[:, 0], w[:, 1])
        return np.asarray(out[0]).ravel(), np.asarray(out[1]).ravel()

    def joints(self, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured joint angles [rad] and velocity estimate [rad/s] (numeric, stateful)."""
        started = 0.0 if self._q_prev is None else 1.0
        prev = np.zeros(self.n) if self._q_prev is None else self._q_prev
        qq, est = (np.asarray(v).ravel() for v in self._joints_fn(q, qdot, prev, started))
        self._q_prev = qq
        return qq, est
