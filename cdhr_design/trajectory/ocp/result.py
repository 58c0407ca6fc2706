"""The result of the OCP: :class:`OcpResult` (the plan on its grid, the solver's
statistics, exports) and its re-simulation open loop on a model (:class:`Resimulation`,
:func:`execute_open_loop`)."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...fileio import atomic_write_text
from ...models.system import System
from ...results import Result, Status
from .grid import hold_function
from .models import execution_model
from .statemap import map_state

__all__ = ["OcpResult", "Resimulation", "execute_open_loop"]


@dataclass(frozen=True, eq=False)
class Resimulation:
    """A plan executed open loop on a model (zero-order-hold voltages).

    Attributes
    ----------
    t : (M,) times [s]
    q : (M, n) joint angles [rad]
    ee, ee_ref : (M, 3) end-effector position and reference [m], world frame
    deviation : (M,) |ee - ee_ref| [m]
    rms_deviation, max_deviation : float
        Along the path [m].
    target_deviation : float
        At the end of the horizon [m].
    model : str
        Name and variant of the model simulated.
    simulation : SimulationResult
        The full run (all states and inputs).
    """

    t: np.ndarray
    q: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    deviation: np.ndarray
    rms_deviation: float
    max_deviation: float
    target_deviation: float
    model: str
    simulation: Any = field(repr=False, default=None)


@dataclass(frozen=True, eq=False)
class OcpResult(Result):
    """A solved OCP.

    Attributes
    ----------
    t : (N+1,) grid [s]
    x : (N+1, nx) states at the grid points
    u : (N+1, nu) voltages at the grid points [V]
    hold : str
        ``"linear"``: the voltage is linear between grid points; ``"zero"``: ``u[k]`` is
        held on [t_k, t_k+1) (the last row repeats the last interval's).
    ee, ee_ref : (N+1, 3) predicted end effector and reference [m], world frame
    deviation : (N+1,) |ee - ee_ref| [m]
    objective : float
        Optimal value (dimensionless, see :class:`~.settings.OcpWeights`).
    status : Status
        ``SOLVED`` (IPOPT's ``Solve_Succeeded``) or ``SOLVED_INACCURATE``
        (``Solved_To_Acceptable_Level``); a failed solve raises :class:`~.diagnosis.OcpError`.
    solver_status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    time_s : float
        Wall time of the IPOPT solve [s].
    build_time_s : float
        Wall time to build the NLP (transcription, warm start) [s].
    method : str
        Transcription and its scheme, e.g. ``"collocation (radau, degree 3)"``.
    state_names, input_names : tuple of str
    model : System
        The model planned on.
    reference : TrackingReference
    history : dict
        IPOPT's per-iteration ``obj`` and ``inf_pr``, and its ``timings`` [s].
    final_time : float
        T [s] (equals the reference duration unless ``free_time``).
    max_constraint_violation : float
        Largest scaled constraint violation at the solution.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    hold: str
    ee: np.ndarray
    ee_ref: np.ndarray
    deviation: np.ndarray
    objective: float
    status: Status
    iterations: int
    time_s: float
    method: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    solver_status: str = ""
    build_time_s: float = 0.0
    final_time: float = 0.0
    max_constraint_violation: float = 0.0
    model: Any = field(repr=False, default=None)
    reference: Any = field(repr=False, default=None)
    history: dict = field(repr=False, default_factory=dict)

    @property
    def rms_deviation(self) -> float:
        """Root-mean-square predicted deviation over the grid [m]."""
        return float(np.sqrt(np.mean(self.deviation**2)))

    @property
    def target_deviation(self) -> float:
        """Predicted deviation at the end [m]."""
        return float(self.deviation[-1])

    def state(self, name: str) -> np.ndarray:
        """History of the state called ``name`` at the grid points."""
        return self.x[:, self.state_names.index(name)]

    @property
    def intervals(self) -> int:
        """Number of grid intervals N."""
        return len(self.t) - 1

    def inputs(self, t) -> np.ndarray:
        """The planned voltages at time ``t`` [s] ((nu,), [V])."""
        return hold_function(self.t, self.u, self.hold)(float(t))

    def resimulate(self, system_full: System | None = None, *, rate: float = 200.0,
                   x0=None) -> Resimulation:
        """Execute the plan open loop with the simulator.

        Parameters
        ----------
        system_full : System, optional
            Model to run (default :func:`execution_model` of the robot). The initial state
            is the OCP's, mapped by :func:`map_state`.
        rate : float
            Sample rate of the inputs and the recording [Hz], rounded up to an integer
            multiple of the grid rate: the voltages are sent as the samples of the plan
            (held for a sample period, as the digital controller does).
        x0 : array_like, optional
            Initial state of ``system_full`` (default: the OCP's, mapped).

        Returns
        -------
        Resimulation
        """
        model = self.model
        system_full = execution_model(model.robot_model.robot) if system_full is None \
            else system_full
        h = self.final_time / self.intervals
        per = max(1, math.ceil(rate * h - 1e-9))
        if x0 is None:
            x0 = map_state(self.x[0], model, system_full, self.u[0])
        ref = self.reference
        scale = ref.duration / self.final_time

        def ee_ref(t):
            return ref.ee_at(np.asarray(t) * scale)[0]

        return execute_open_loop(system_full, self.final_time, per / h, x0, self.inputs, ee_ref,
                        ref.base)

    # -- export ---------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The result as JSON-ready data (SI units)."""
        return {
            "reference": getattr(self.reference, "name", ""),
            "robot": self.model.robot_model.robot.name if self.model is not None else "",
            "method": self.method, "status": Status(self.status).value,
            "solver_status": self.solver_status, "iterations": self.iterations,
            "objective": self.objective, "time_s": self.time_s,
            "build_time_s": self.build_time_s, "final_time_s": self.final_time,
            "rms_deviation_m": self.rms_deviation,
            "target_deviation_m": self.target_deviation,
            "max_constraint_violation": self.max_constraint_violation,
            "t_s": self.t.tolist(), "state_names": list(self.state_names),
            "input_names": list(self.input_names), "hold": self.hold, "x": self.x.tolist(),
            "u_V": self.u.tolist(), "ee_m": self.ee.tolist(), "ee_ref_m": self.ee_ref.tolist(),
            "deviation_m": self.deviation.tolist(),
        }

    def table(self) -> str:
        """The solve and the predicted deviations as text (deviations in mm)."""
        return "\n".join([
            f"optimal control: {self.method}, N = {self.intervals}",
            f"status {Status(self.status).value} (IPOPT {self.solver_status}), "
            f"{self.iterations} iterations, {self.time_s:.2f} s solve + "
            f"{self.build_time_s:.2f} s build",
            f"objective {self.objective:.6g}, final time {self.final_time:.4g} s, largest "
            f"scaled constraint violation {self.max_constraint_violation:.3g}",
            f"predicted end-effector deviation: RMS {1e3 * self.rms_deviation:.3f} mm, "
            f"at the target {1e3 * self.target_deviation:.3f} mm"])

    def plot(self, path=None, **kw):
        """The planned voltages and the predicted end-effector deviation against time
        (:func:`cdhr_design.plotting.ocp.plot_ocp_result`)."""
        from ...plotting.ocp import plot_ocp_result

        return plot_ocp_result(self, path=path, **kw)

    def to_csv(self, path=None) -> str:
        """CSV of the grid: t, states, voltages (see :attr:`hold`), ee, ee_ref,
        deviation (SI). Written atomically to ``path`` if given."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["t_s", *self.state_names, *[f"{n}_V" for n in self.input_names],
                    "ee_x_m", "ee_y_m", "ee_z_m", "ee_ref_x_m", "ee_ref_y_m", "ee_ref_z_m",
                    "deviation_m"])
        u = self.u
        for k in range(len(self.t)):
            w.writerow([f"{v:.10g}" for v in (self.t[k], *self.x[k], *u[k], *self.ee[k],
                                              *self.ee_ref[k], self.deviation[k])])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text


#: simulated time [s] from which an open-loop run is compiled: the model's gcc time
#: against the integration it saves (measured: the six-joint arm 2.1 s of gcc, its
#: integration 20 -> 7 ms per simulated second; the spatial robot 4.4 s, 52 -> 17 ms;
#: the quick report's 5 s windows are not worth it, its cold run 20.8 -> 22.8 s)
COMPILE_FROM_S = 60.0


def execute_open_loop(system: System, t_final: float, rate: float, x0, inputs, ee_ref,
                      base) -> Resimulation:
    """Simulate ``inputs(t)`` [V] open loop for ``t_final`` [s], sampled and recorded at
    ``rate`` [Hz] from ``x0``, and measure the end-effector deviation from ``ee_ref(t)``
    [m] (world frame: the model's end effector moved by the 4x4 ``base``)."""
    from ...compile_cache import have_compiler
    from ...simulation import simulate

    # compiled where a compiler is and the run is long enough to repay the compilation
    # (the same numbers, the integration 3x faster)
    sim = simulate(system, t_final, x0=x0, inputs=inputs, rate=rate,
                   outputs=["chain.ee", "chain.q"], rtol=1e-8, atol=1e-10,
                   compile_c=have_compiler() and t_final >= COMPILE_FROM_S)
    ee = sim.output("chain.ee") @ np.asarray(base)[:3, :3].T + np.asarray(base)[:3, 3]
    ref = ee_ref(sim.t)
    dev = np.linalg.norm(ee - ref, axis=1)
    opts = (system.robot_model.options if system.robot_model else None)
    label = system.name
    if opts is not None:
        law = opts.friction_law if opts.friction else "off"
        label = f"{system.name} ({opts.cable} cables, {opts.actuator}, friction {law})"
    return Resimulation(t=sim.t, q=np.atleast_2d(sim.output("chain.q")), ee=ee, ee_ref=ref,
                        deviation=dev, rms_deviation=float(np.sqrt(np.mean(dev**2))),
                        max_deviation=float(dev.max()), target_deviation=float(dev[-1]),
                        model=label, simulation=sim)
