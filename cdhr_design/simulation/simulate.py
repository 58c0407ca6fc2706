"""Integrate a System, optionally with a discrete controller in the loop.

The inputs are held constant between sample instants (zero-order hold at ``rate``, the
200 Hz of the real-time target of appendix C by default), exactly as a digital
controller drives the motor drivers. Integration inside each interval is by a stiff
implicit method: CasADi's CVODES (BDF, default) or IDAS, scipy's BDF / Radau, or a
fixed-step Rosenbrock method (RODAS3, :mod:`.rosenbrock`: ``substeps`` steps per
sample, no restart cost; for long closed-loop runs see :mod:`.sampled`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import casadi as ca
import numpy as np

from ..models.system import System
from ..results import Result, Status
from .arrays import call
from .errors import SimulationError, SimulationInputError
from .memo import ModelMemo

__all__ = ["METHODS", "Controller", "SimulationError", "SimulationInputError",
           "SimulationResult", "make_result", "measurement_function", "simulate"]

METHODS = ("cvodes", "idas", "bdf", "radau", "rodas3")


class Controller(Protocol):
    """A discrete controller run at the sample rate.

    ``measurements`` names the system outputs (or states) it reads; ``step`` returns the
    full input vector of the system, held until the next sample.
    """

    measurements: Sequence[str]

    def reset(self) -> None:
        """Clear the controller's internal state before a run."""

    def step(self, t: float, y: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
        """Input vector at sample time ``t`` [s] from the measurements ``y``."""


@dataclass(frozen=True, eq=False)
class SimulationResult(Result):
    """Time histories of a simulation run (all SI).

    A run that fails raises :class:`SimulationError`, so a result's ``status`` is always
    ``solved``.

    Attributes
    ----------
    t : (N+1,) sample instants [s]
    x : (N+1, nx) states
    u : (N+1, nu) inputs held on [t_k, t_k+1) (the last row repeats the previous one)
    outputs : dict of name -> (N+1, k) arrays of the requested outputs
    method : integration method; rate : sample rate [Hz]; wall_time : [s]
    energy : (N+1,) stored energy H(x(t)) [J]
    supplied_energy, dissipated_energy : (N+1,) time integrals of the supplied and
        dissipated power from t = 0 [J], integrated with the states (quadratures)
    """

    system_name: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    outputs: dict[str, np.ndarray]
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    method: str
    rate: float
    wall_time: float
    energy: np.ndarray = field(default_factory=lambda: np.zeros(0))
    supplied_energy: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dissipated_energy: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def state(self, name: str) -> np.ndarray:
        """History of the state called ``name``."""
        return self.x[:, self.state_names.index(name)]

    def input(self, name: str) -> np.ndarray:
        """History of the input called ``name``."""
        return self.u[:, self.input_names.index(name)]

    def output(self, name: str) -> np.ndarray:
        """History of output ``name`` ((N+1,) or (N+1, k))."""
        if name not in self.outputs:
            raise KeyError(f"output {name!r} was not recorded (recorded: "
                           f"{', '.join(self.outputs)})")
        y = self.outputs[name]
        return y[:, 0] if y.shape[1] == 1 else y

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time."""
        return float(self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12)

    @property
    def status(self) -> Status:
        """``solved``: the integration reached ``t[-1]`` (a failure raises)."""
        return Status.SOLVED

    def table(self) -> str:
        """System, method, samples, duration and timing of the run, one line each."""
        rows = [f"simulation of {self.system_name} with {self.method}",
                f"  duration        {self.t[-1] - self.t[0]:.6g} s in {len(self.t) - 1} "
                f"samples at {self.rate:g} Hz",
                f"  states, inputs  {len(self.state_names)}, {len(self.input_names)}",
                f"  outputs         {', '.join(self.outputs) or '-'}",
                f"  wall time       {self.wall_time:.4g} s (real-time factor "
                f"{self.real_time_factor:.4g})"]
        if self.energy.size:
            rows.append(f"  energy          stored {self.energy[-1] - self.energy[0]:.6g} J, "
                        f"supplied {self.supplied_energy[-1]:.6g} J, dissipated "
                        f"{self.dissipated_energy[-1]:.6g} J")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """``{system, method, rate_Hz, wall_time_s, status, state_names, input_names, t_s,
        x, u, outputs: {name: (N+1, k) list}, energy_J, supplied_energy_J,
        dissipated_energy_J}`` (SI)."""
        return {"system": self.system_name, "method": self.method, "rate_Hz": self.rate,
                "wall_time_s": self.wall_time, "status": self.status.value,
                "state_names": list(self.state_names), "input_names": list(self.input_names),
                "t_s": self.t, "x": self.x, "u": self.u,
                "outputs": dict(self.outputs),
                "energy_J": self.energy, "supplied_energy_J": self.supplied_energy,
                "dissipated_energy_J": self.dissipated_energy}

    def plot(self, path: str | Path | None = None, *, outputs: Sequence[str] | None = None,
             **kw: Any) -> Any:
        """The outputs against time, saved to ``path`` if given (see
        :func:`cdhr_design.plotting.simulation.plot_simulation` for ``outputs``,
        ``labels``, ``title``)."""
        from ..plotting.simulation import plot_simulation

        return plot_simulation(self, outputs=outputs, path=path, **kw)


def _input_function(inputs, nu: int) -> Callable[[float], np.ndarray]:
    if inputs is None:
        return lambda _t: np.zeros(nu)
    if callable(inputs):
        def fun(t):
            u = np.asarray(inputs(t), dtype=float).reshape(-1)
            if u.size != nu:
                raise SimulationInputError(f"inputs(t) returned {u.size} values, the "
                                           f"system has {nu}")
            return u
        return fun
    const = np.asarray(inputs, dtype=float).reshape(-1)
    if const.size != nu:
        raise SimulationInputError(f"inputs has {const.size} values, the system has {nu}")
    return lambda _t: const


def simulate(system: System, t_final: float, *, x0=None, inputs=None,
             controller: Controller | None = None, reference=None, rate: float = 200.0,
             method: str = "cvodes", rtol: float = 1e-8, atol: float = 1e-10,
             outputs: Sequence[str] | None = None, compile_c: bool = False,
             progress: Callable[[float], None] | None = None,
             substeps: int = 5) -> SimulationResult:
    """Simulate ``system`` from ``x0`` for ``t_final`` seconds.

    Parameters
    ----------
    system : System
        Assembled model.
    t_final : float
        Duration [s].
    x0 : array, optional
        Initial state (default zero).
    inputs : array or callable, optional
        Constant input vector or a function t [s] -> input vector, sampled at the sample
        instants and held (added to the controller output when both are given).
    controller : Controller, optional
        Discrete controller in the loop, run at ``rate``.
    reference : callable, optional
        t [s] -> reference passed to the controller.
    rate : float
        Sample rate [Hz] of the hold and of the recorded histories.
    method : str
        ``"cvodes"`` (default), ``"idas"``, ``"bdf"``, ``"radau"`` or ``"rodas3"``
        (fixed step, ``substeps`` per sample; ``rtol``/``atol`` unused).
    rtol, atol : float
        Integrator tolerances.
    outputs : sequence of str, optional
        Outputs to record (default: all signals of the system).
    compile_c : bool
        ``cvodes``/``idas``: compile the model with its Jacobian
        (:func:`~cdhr_design.compile_cache.compiled`, once per model, kept in the compile
        cache and shared by every integrator of the model, one per segment length): the
        same numbers, the integration about 3x faster (the spatial robot's 245 s OCP
        replay: 4.4 s of gcc, then 4.2 s of integration against 12.7 s).
    progress : callable, optional
        Called with the fraction done (0..1) about every 5 %.
    substeps : int
        ``method="rodas3"``: Rosenbrock steps per sample period.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        If the integrator fails, with the time and the solver's message.
    SimulationInputError
        If the method, duration, rate, ``x0`` or ``inputs`` is wrong.
    """
    if method not in METHODS:
        raise SimulationInputError(f"method must be one of {METHODS}, got {method!r}")
    if not (t_final > 0 and rate > 0):
        raise SimulationInputError(f"t_final and rate must be positive, got {t_final!r} s "
                                   f"and {rate!r} Hz")
    dt = 1.0 / rate
    steps = max(1, int(round(t_final * rate)))
    t = np.arange(steps + 1) * dt
    x = np.zeros(system.nx) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if x.size != system.nx:
        raise SimulationInputError(f"x0 has {x.size} entries, the system has {system.nx} "
                                   "states")
    ufun = _input_function(inputs, system.nu)
    names = [n for n in system.outputs if not n.endswith((".effort", ".flow"))] \
        if outputs is None else list(outputs)
    meas = None
    if controller is not None:
        controller.reset()
        meas = measurement_function(system, controller.measurements)
    step = _stepper(system, dt, method, rtol, atol, compile_c, substeps)
    xs = np.zeros((steps + 1, system.nx))
    us = np.zeros((steps + 1, max(system.nu, 0)))
    qs = np.zeros((steps, 2))
    xs[0] = x
    start = time.perf_counter()
    open_loop = controller is None and method in ("cvodes", "idas")
    if open_loop:
        us[:-1] = np.array([ufun(tk) for tk in t[:-1]]).reshape(steps, system.nu)
        xs[1:], qs[:] = _run_open_loop(system, dt, method, rtol, atol, x, us[:-1], steps,
                                       compile_c)
    else:
        next_report = 0.05
        for k in range(steps):
            u = ufun(t[k])
            if controller is not None:
                r = None if reference is None else np.asarray(reference(t[k]), float)
                u = u + np.asarray(controller.step(t[k], meas(x, u), r), float).reshape(-1)
            us[k] = u
            try:
                x, qs[k] = step(x, u)
            except RuntimeError as exc:
                raise SimulationError(f"{method} failed in [{t[k]:.4g}, {t[k + 1]:.4g}] s: "
                                      f"{_last_line(exc)}") from None
            xs[k + 1] = x
            if progress is not None and (k + 1) / steps >= next_report:
                progress((k + 1) / steps)
                next_report += 0.05
    wall = time.perf_counter() - start
    us[-1] = us[-2] if steps else us[-1]
    if progress is not None:
        progress(1.0)
    return make_result(system, t, xs, us, qs, names, method, rate, wall)


def make_result(system: System, t: np.ndarray, xs: np.ndarray, us: np.ndarray,
                qs: np.ndarray, names: Sequence[str], method: str, rate: float,
                wall: float, parameters: np.ndarray | None = None,
                compile_c: bool = False) -> SimulationResult:
    """A :class:`SimulationResult` from the state and input histories and the per-sample
    (supplied, dissipated) energies ``qs`` [J]: evaluates the outputs ``names`` and the
    stored energy (with the values ``parameters`` of a system's symbolic parameters),
    compiled with ``compile_c`` (:func:`~cdhr_design.compile_cache.compiled_if_possible`).

    Raises
    ------
    SimulationError
        If a state is not finite (names the first such time).
    """
    steps = len(t) - 1
    if not np.all(np.isfinite(xs)):
        bad = int(np.argmax(~np.all(np.isfinite(xs), axis=1)))
        raise SimulationError(f"{method}: state not finite at t = {t[bad]:.4g} s",
                              status="not_finite")
    params = system.parameters
    if params is not None and parameters is None:
        raise SimulationInputError(f"system {system.name!r} has symbolic parameters: "
                                   "give their values")
    pin = [] if params is None else [np.asarray(parameters, float)]
    ymap, hmap = _output_maps(system, tuple(names), steps + 1, bool(compile_c))
    ymat = call(ymap, xs.T, us.T, *pin)[0].T
    recorded, col = {}, 0
    for n in names:
        k = int(system.outputs[n].numel())
        recorded[n] = ymat[:, col:col + k]
        col += k
    energy = call(hmap, xs.T, *pin)[0].ravel()
    return SimulationResult(system_name=system.name, t=t, x=xs, u=us, outputs=recorded,
                            state_names=system.state_names, input_names=system.input_names,
                            method=method, rate=rate, wall_time=wall, energy=energy,
                            supplied_energy=np.concatenate([[0.0], np.cumsum(qs[:, 0])]),
                            dissipated_energy=np.concatenate([[0.0], np.cumsum(qs[:, 1])]))


#: the output and energy maps per (system, outputs, samples, compiled): a sweep's runs of
#: one model (its cable material symbolic) build them once
_OUTPUT_MAPS = ModelMemo(32)


def _output_maps(system: System, names: tuple[str, ...], samples: int, compile_c: bool):
    return _OUTPUT_MAPS.get((system,), (names, samples, compile_c),
                            lambda: _build_output_maps(system, names, samples, compile_c))


def _build_output_maps(system: System, names: tuple[str, ...], samples: int,
                       compile_c: bool):
    params = system.parameters
    if params is None:
        yfun, hfun = system.output_function(list(names)), system.energy_function
    else:
        expr = ca.vertcat(*[ca.vec(system.outputs[n]) for n in names]) if names \
            else ca.SX(0, 1)
        yfun = ca.Function("outputs", [system.x, system.u, params], [expr])
        hfun = ca.Function("energy", [system.x, params], [system.energy])
    if compile_c:
        from ..compile_cache import compiled_if_possible

        yfun, hfun = compiled_if_possible(yfun), compiled_if_possible(hfun)
    # the parameters, if any, are one column for every sample (not repeated)
    one = params is not None
    return (yfun.map("outputs", "serial", samples, [2] if one else [], []),
            hfun.map("energy", "serial", samples, [1] if one else [], []))


def measurement_function(system: System, names: Sequence[str], symbolic: bool = False):
    """(x, u) -> the named outputs or states of ``system``, stacked: a numpy callable, or
    with ``symbolic`` the CasADi Function (x, u[, p]), ``p`` the system's symbolic
    parameters if it has any.

    Raises
    ------
    SimulationInputError
        If a name is neither an output nor a state of ``system``.
    """
    exprs = []
    for n in names:
        if n in system.outputs:
            exprs.append(ca.vec(system.outputs[n]))
        elif n in system.state_names:
            exprs.append(system.x[system.state_index(n)])
        else:
            raise SimulationInputError(f"controller measurement {n!r} is neither an "
                                       f"output nor a state of {system.name!r}")
    params = system.parameters
    if symbolic:
        # (x, u[, p]): a system with symbolic parameters takes them as a third input
        pin = [] if params is None else [params]
        return ca.Function("meas", [system.x, system.u, *pin], [ca.vertcat(*exprs)])
    fun = ca.Function("meas", [system.x, system.u], [ca.vertcat(*exprs)])
    return lambda x, u: np.asarray(fun(x, u)).ravel()


#: integrators per (system, sample time, method, tolerances, samples, compiled)
_CACHE = ModelMemo(256)


def _integrator(system: System, dt: float, method: str, rtol: float, atol: float,
                steps: int = 1, compile_c: bool = False):
    """CasADi integrator over ``steps`` samples of length dt with the input as parameter;
    supplied and dissipated power are integrated as quadratures.

    Integrators are cached per system and settings, so repeated runs (and, with
    ``compile_c``, the C compilation) reuse them.
    """
    return _CACHE.get((system,), (dt, method, rtol, atol, steps, compile_c),
                      lambda: _build_integrator(system, dt, method, rtol, atol, steps,
                                                compile_c))


def _build_integrator(system: System, dt: float, method: str, rtol: float, atol: float,
                      steps: int, compile_c: bool):
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 50000}
    tout = dt * np.arange(1, steps + 1) if steps > 1 else dt
    if compile_c:
        # the model and its Jacobian compiled once per model and kept in the compile
        # cache: every integrator of the model (one per segment length) calls the library
        model = _MODELS.get((system,), (), lambda: _compiled_model(system))
        x, p = ca.MX.sym("x", system.nx), ca.MX.sym("p", system.nu)
        out = model(x, p)
        dae = {"x": x, "p": p, "ode": out[:system.nx], "quad": out[system.nx:]}
    else:
        dae = {"x": system.x, "p": system.u, "ode": system.xdot,
               "quad": ca.vertcat(system.supplied, system.dissipation)}
    return ca.integrator("F", method, dae, 0.0, tout, opts)


#: compiled right-hand side (with the supplied and dissipated power) and its Jacobian
#: per system
_MODELS = ModelMemo(32)


def _compiled_model(system: System) -> ca.Function:
    from ..compile_cache import compiled

    fun = ca.Function("ode_power", [system.x, system.u],
                      [ca.vertcat(system.xdot, system.supplied, system.dissipation)])
    return compiled(fun, jacobian=True)


def _segments(us: np.ndarray) -> list[tuple[int, int]]:
    """Runs of identical consecutive input rows: (start, length)."""
    out, start = [], 0
    for k in range(1, len(us) + 1):
        if k == len(us) or not np.array_equal(us[k], us[start]):
            out.append((start, k - start))
            start = k
    return out


def _run_open_loop(system, dt, method, rtol, atol, x0, us, steps, compile_c=False):
    """Integrate piecewise-constant inputs without restarting inside constant runs."""
    xs = np.zeros((steps, system.nx))
    qs = np.zeros((steps, 2))
    x = x0
    for start, length in _segments(us):
        integ = _integrator(system, dt, method, rtol, atol, length, compile_c)
        try:
            out = integ(x0=x, p=us[start])
        except RuntimeError as exc:
            raise SimulationError(f"{method} failed in [{start * dt:.4g}, "
                                  f"{(start + length) * dt:.4g}] s: {_last_line(exc)}") from None
        xf = np.asarray(out["xf"]).reshape(system.nx, length)
        qf = np.asarray(out["qf"]).reshape(2, length)
        xs[start:start + length] = xf.T
        qs[start:start + length] = np.diff(np.hstack([np.zeros((2, 1)), qf]), axis=1).T
        x = xf[:, -1]
    return xs, qs


def _last_line(exc: Exception) -> str:
    lines = [ln for ln in str(exc).splitlines() if ln.strip()]
    for ln in lines:
        if "returned" in ln or "failed" in ln.lower():
            return ln.strip()[:240]
    return (lines[-1] if lines else repr(exc))[:240]


def _stepper(system: System, dt: float, method: str, rtol: float, atol: float,
             compile_c: bool = False, substeps: int = 5):
    if method == "rodas3":
        from .rosenbrock import rosenbrock_step

        F = rosenbrock_step(system, dt, substeps)

        def step(x, u):
            xf, qf = F(x, u)
            return np.asarray(xf).ravel(), np.asarray(qf).ravel()
        return step
    if method in ("cvodes", "idas"):
        F = _integrator(system, dt, method, rtol, atol, 1, compile_c)

        def step(x, u):
            out = F(x0=x, p=u)
            return np.asarray(out["xf"]).ravel(), np.asarray(out["qf"]).ravel()
        return step
    from scipy.integrate import solve_ivp

    # quadratures of supplied and dissipated power appended as two extra states
    rhs = ca.vertcat(system.xdot, system.supplied, system.dissipation)
    z = ca.vertcat(system.x, ca.SX.sym("E", 2))
    rhs = ca.substitute(rhs, system.x, z[:system.nx])
    f = ca.Function("f", [z, system.u], [rhs])
    jac = ca.Function("J", [z, system.u], [ca.jacobian(rhs, z)])
    scipy_method = {"bdf": "BDF", "radau": "Radau"}[method]

    def step(x, u):
        sol = solve_ivp(lambda _t, zz: np.asarray(f(zz, u)).ravel(), (0.0, dt),
                        np.concatenate([x, [0.0, 0.0]]), method=scipy_method,
                        jac=lambda _t, zz: np.asarray(jac(zz, u)), rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(sol.message)
        return sol.y[:-2, -1], sol.y[-2:, -1]
    return step
