"""A whole sampled-data run -- plant and discrete controller -- as one CasADi evaluation.

When the controller is itself a CasADi Function of (controller state, measurements,
reference, exogenous signal), a control period is the composition

    y_k = meas(x_k),  (z_k+1, u_k, log_k) = ctrl(z_k, y_k, r_k, w_k),
    x_k+1 = Phi(x_k, u_k)  (fixed-step Rosenbrock over the period, :mod:`.rosenbrock`),

and ``mapaccum`` strings the periods of a run together: the loop over samples runs in
CasADi's virtual machine (or compiled C), not in Python.  References and exogenous
signals (sensor noise) are computed beforehand, so a run is reproducible and identical
to stepping the same Function sample by sample.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..compile_cache import compiled
from ..models.system import System
from ..results import Result, Status
from .arrays import call
from .memo import ModelMemo
from .rosenbrock import rosenbrock_step
from .simulate import (
    SimulationError,
    SimulationInputError,
    SimulationResult,
    make_result,
    measurement_function,
)

__all__ = ["SampledRun", "period_function", "simulate_sampled"]


@dataclass(frozen=True, eq=False)
class SampledRun(Result):
    """Result of :func:`simulate_sampled`: the plant's histories and the controller's
    per-sample log (``logs[k]`` is what the controller computed at ``t[k]``).

    Attributes
    ----------
    result : SimulationResult
        The plant's histories (SI).
    logs : numpy.ndarray
        (N, n_log) the controller's log row of each sample (its own units).
    z_final : numpy.ndarray
        The controller's state after the last sample.
    """

    result: SimulationResult
    logs: np.ndarray
    z_final: np.ndarray

    @property
    def status(self) -> Status:
        """``solved``: the run reached its end (a diverging run raises)."""
        return Status.SOLVED

    def table(self) -> str:
        """The plant run's table and the size of the controller log."""
        return (f"{self.result.table()}\n  controller log  {self.logs.shape[0]} samples x "
                f"{self.logs.shape[1] if self.logs.ndim > 1 else 1} values")

    def to_dict(self) -> dict[str, Any]:
        """``{"status", "result": SimulationResult.to_dict(), "logs", "z_final"}``."""
        return {"status": self.status.value, "result": self.result.to_dict(),
                "logs": self.logs, "z_final": self.z_final}

    def plot(self, path: str | Path | None = None, **kw: Any) -> Any:
        """The plant's outputs against time (see :meth:`SimulationResult.plot`)."""
        return self.result.plot(path, **kw)


#: period maps per (system, controller, measurements, dt, substeps, compiled)
_CACHE = ModelMemo(64)


def period_function(system: System, controller: ca.Function, measurements: Sequence[str],
                    dt: float, substeps: int, compile_c: bool = False) -> ca.Function:
    """One control period of plant and discrete controller as a CasADi Function.

    ``(s, [r; w; p]) -> (s_next, [u; q; log])``: ``s`` stacks the plant state and the
    controller state; ``r``, ``w``, ``p`` are the reference, the exogenous signal and the
    system's symbolic parameters; ``u`` the held command, ``q`` the (supplied,
    dissipated) energy over the period [J] and ``log`` the controller's log row.  The
    plant advances by ``substeps`` Rosenbrock steps over ``dt`` [s]
    (:func:`~.rosenbrock.rosenbrock_step`).  Cached per system and controller."""
    return _CACHE.get((system, controller), (tuple(measurements), dt, substeps, compile_c),
                      lambda: _period(system, controller, measurements, dt, substeps,
                                      compile_c))


def _period(system: System, controller: ca.Function, measurements: Sequence[str],
            dt: float, substeps: int, compile_c: bool) -> ca.Function:
    plant = rosenbrock_step(system, dt, substeps, compile_c=compile_c)
    meas = measurement_function(system, measurements, symbolic=True)
    # compiled: the plant's step is a library shared by every controller of the model
    # (rosenbrock_step); the controller and the measurements are compiled apart, small
    sym = ca.MX if compile_c else ca.SX
    params = system.parameters
    p = sym.sym("p", 0 if params is None else params.numel())
    pin = [] if params is None else [p]
    nx, nz = system.nx, controller.size1_in(0)
    s = sym.sym("s", nx + nz)
    x, z = s[:nx], s[nx:]
    r = sym.sym("r", controller.size1_in(2))
    w = sym.sym("w", controller.size1_in(3))
    if compile_c:
        ys = ca.SX.sym("x", nx)
        ps = [ca.SX.sym("p", p.shape[0])] if pin else []
        zs, rs, ws = (ca.SX.sym(n, controller.size1_in(k)) for n, k in (("z", 0), ("r", 2),
                                                                         ("w", 3)))
        law = compiled(ca.Function("control_law", [zs, ys, rs, ws, *ps], controller(
            zs, meas(ys, ca.SX.zeros(system.nu), *ps), rs, ws)))
        z_next, u, log = law(z, x, r, w, *pin)
    else:
        y = meas(x, sym.zeros(system.nu), *pin)
        z_next, u, log = controller(z, y, r, w)
    x_next, q = plant(x, u, *pin)
    return ca.Function("period", [s, ca.vertcat(r, w, p)],
                       [ca.vertcat(x_next, z_next), ca.vertcat(u, q, log)])


def simulate_sampled(system: System, controller: ca.Function, t_final: float, *,
                     x0: np.ndarray, z0: np.ndarray, references: np.ndarray,
                     exogenous: np.ndarray | None = None,
                     measurements: Sequence[str], rate: float = 200.0, substeps: int = 5,
                     outputs: Sequence[str] | None = None,
                     progress: Callable[[float], None] | None = None,
                     chunks: int = 20, parameters: np.ndarray | None = None,
                     compile_c: bool = False) -> SampledRun:
    """Simulate ``system`` under a discrete CasADi ``controller`` for ``t_final`` seconds.

    Parameters
    ----------
    system : assembled model (inputs = the controller's commands)
    controller : Function (z, y, r, w) -> (z_next, u, log): state, measurements (the
        ``measurements`` outputs or states of ``system``, stacked), reference, exogenous
        signal (e.g. sensor noise)
    t_final : duration [s]
    x0, z0 : initial plant and controller states
    references : (steps, nr) reference at each sample instant t_k = k / rate
    exogenous : (steps, nw) exogenous signal at each sample (default zeros)
    rate : sample rate [Hz]
    substeps : Rosenbrock steps per sample period (:func:`~.rosenbrock.rosenbrock_step`)
    outputs : system outputs to record (default: all signals)
    progress : called with the fraction done after each of ``chunks`` pieces of the run
    chunks : number of pieces the run is evaluated in (progress; divergence is detected
        at the end of a piece and the run stopped there)
    parameters : values of the system's symbolic parameters (``system.parameters``, e.g.
        :func:`~cdhr_design.models.robots.build` with ``symbolic_cable``)
    compile_c : compile with the system's C compiler: the plant's Rosenbrock step once
        per model (:func:`~.rosenbrock.rosenbrock_step`, shared by every controller,
        design and step size of that model: 3.6 s of gcc for the six-joint model) and the
        control law with the measurements apart (small); runs are then several times
        faster.  The libraries are kept in the user's compile cache
        (:mod:`cdhr_design.compile_cache`) for later runs and other processes

    Returns
    -------
    SampledRun

    Raises
    ------
    SimulationError
        If the state stops being finite (a diverging loop), naming the piece of the run.
    SimulationInputError
        If the duration or rate is not positive, or an array has the wrong shape.
    """
    if not (t_final > 0 and rate > 0):
        raise SimulationInputError(f"t_final and rate must be positive, got {t_final!r} s "
                                   f"and {rate!r} Hz")
    dt = 1.0 / rate
    steps = max(1, int(round(t_final * rate)))
    nr, nw = controller.size1_in(2), controller.size1_in(3)
    refs = np.asarray(references, float)
    ex = np.zeros((steps, nw)) if exogenous is None else np.asarray(exogenous, float)
    for name, arr, k in (("references", refs, nr), ("exogenous", ex, nw)):
        if arr.shape != (steps, k):
            raise SimulationInputError(f"{name}: expected shape ({steps}, {k}) (one row per "
                                       f"sample of {t_final:g} s at {rate:g} Hz), got "
                                       f"{arr.shape}")
    x0 = np.asarray(x0, float).reshape(-1)
    z0 = np.asarray(z0, float).reshape(-1)
    if x0.size != system.nx or z0.size != controller.size1_in(0):
        raise SimulationInputError(f"x0/z0: expected {system.nx} and "
                                   f"{controller.size1_in(0)} entries, got {x0.size} and "
                                   f"{z0.size}")
    params = system.parameters
    n_p = 0 if params is None else params.numel()
    pv = np.zeros(0) if parameters is None else np.asarray(parameters, float).reshape(-1)
    if pv.size != n_p:
        raise SimulationInputError(f"parameters: system {system.name!r} has {n_p} symbolic "
                                   f"parameters, got {pv.size} values")
    period = period_function(system, controller, measurements, dt, substeps, compile_c)
    nx, nu = system.nx, system.nu
    sw = np.hstack([refs, ex, np.tile(pv, (steps, 1))]).T
    bounds = np.unique(np.linspace(0, steps, min(chunks, steps) + 1).round().astype(int))
    states = np.zeros((steps + 1, nx + z0.size))
    outs = np.zeros((steps, period.size1_out(1)))
    states[0] = np.concatenate([x0, z0])
    start = time.perf_counter()
    runners: dict[int, ca.Function] = {}
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        n = int(b - a)
        runner = runners.get(n) or runners.setdefault(n, period.mapaccum(n))
        s_hist, o_hist = call(runner, states[a], sw[:, a:b])
        states[a + 1:b + 1] = s_hist.T
        outs[a:b] = o_hist.T
        if not np.all(np.isfinite(states[b])):
            raise SimulationError(f"rodas3: state not finite in [{a * dt:.4g}, {b * dt:.4g}] s "
                                  "(the loop diverged)", status="not_finite")
        if progress is not None:
            progress(b / steps)
    wall = time.perf_counter() - start
    t = np.arange(steps + 1) * dt
    xs = states[:, :nx]
    us = np.vstack([outs[:, :nu], outs[-1:, :nu]])
    qs = outs[:, nu:nu + 2]
    names = [n for n in system.outputs if not n.endswith((".effort", ".flow"))] \
        if outputs is None else list(outputs)
    res = make_result(system, t, xs, us, qs, names, "rodas3", rate, wall,
                      parameters=pv if n_p else None, compile_c=compile_c)
    return SampledRun(result=res, logs=outs[:, nu + 2:], z_final=states[-1, nx:])
