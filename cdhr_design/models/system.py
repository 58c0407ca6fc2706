"""The assembled state-space model: f(x, u), outputs, energy, power, linearisation."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..errors import InputError, SolverError

if TYPE_CHECKING:
    from .robots import RobotModel


class EquilibriumError(SolverError):
    """The equilibrium search did not converge."""


@dataclass(frozen=True, eq=False)
class System:
    """A model assembled from port components (see :func:`cdhr_design.models.assemble`).

    Attributes
    ----------
    x, u : ca.SX
        State and input symbols.
    state_names, input_names : tuple of str
        ``"component.state"`` names, in the order of ``x`` and ``u``.
    xdot : ca.SX
        State derivative f(x, u).
    energy : ca.SX
        Stored energy H(x) [J].
    dissipation, supplied : ca.SX
        Dissipated power and power supplied by the inputs [W].
    outputs : dict
        Named output expressions: every component signal and every port's effort and
        flow (``"cables.actuator.effort"``).
    component_states : dict
        Component name -> slice of its states in ``x``.
    components : tuple of str
        Component names, in assembly order.
    parameters : ca.SX or None
        Symbolic parameters the expressions depend on besides ``x`` and ``u`` (a robot
        built with ``symbolic_cable=True``: the cable material's K1, c2, K3, c3, tau_d),
        given values when the model is evaluated or simulated; None for none.
    parameter_names : tuple of str
        Names of ``parameters`` (``"cable_material.K1"``, ...).
    robot_model : RobotModel or None
        What a robot System was built from (:func:`cdhr_design.models.robots.build`):
        the parameter set, the build options, the chain; None for other assemblies.
    """

    name: str
    x: ca.SX
    u: ca.SX
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    xdot: ca.SX
    energy: ca.SX
    dissipation: ca.SX
    supplied: ca.SX
    outputs: dict[str, ca.SX]
    component_states: dict[str, slice]
    components: tuple[str, ...] = ()
    parameters: ca.SX | None = None
    parameter_names: tuple[str, ...] = ()
    robot_model: RobotModel | None = None

    # -- sizes and names -------------------------------------------------------------
    @property
    def nx(self) -> int:
        """Number of states."""
        return int(self.x.numel())

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return int(self.u.numel())

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the available outputs (scalar outputs are expanded with [i])."""
        return tuple(self.outputs)

    def state_index(self, name: str) -> int:
        """Index of the state called ``name`` (``"component.state"``)."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"system {self.name!r} has no state {name!r}") from None

    def input_index(self, name: str) -> int:
        """Index of the input called ``name``."""
        try:
            return self.input_names.index(name)
        except ValueError:
            raise KeyError(f"system {self.name!r} has no input {name!r}") from None

    def states_of(self, component: str, x: np.ndarray) -> np.ndarray:
        """The part of a state vector (or trajectory, states along the last axis) that
        belongs to ``component``."""
        return np.asarray(x)[..., self.component_states[component]]

    # -- CasADi functions -----------------------------------------------------------
    @cached_property
    def f(self) -> ca.Function:
        """CasADi Function (x, u) -> xdot."""
        return ca.Function(f"{self.name}_f", [self.x, self.u], [self.xdot], ["x", "u"],
                           ["xdot"])

    @cached_property
    def power_function(self) -> ca.Function:
        """CasADi Function (x, u) -> (dH/dt, supplied, dissipated) [W]."""
        dh = ca.dot(ca.gradient(self.energy, self.x), self.xdot)
        return ca.Function(f"{self.name}_power", [self.x, self.u],
                           [dh, self.supplied, self.dissipation], ["x", "u"],
                           ["dHdt", "supplied", "dissipated"])

    @cached_property
    def energy_function(self) -> ca.Function:
        """CasADi Function x -> H(x) [J]."""
        return ca.Function(f"{self.name}_H", [self.x], [self.energy], ["x"], ["H"])

    def output_function(self, names: list[str] | None = None) -> ca.Function:
        """CasADi Function (x, u) -> stacked outputs ``names`` (default: all)."""
        names = list(self.outputs) if names is None else list(names)
        for n in names:
            if n not in self.outputs:
                raise KeyError(f"system {self.name!r} has no output {n!r}")
        expr = ca.vertcat(*[ca.vec(self.outputs[n]) for n in names]) if names \
            else ca.SX(0, 1)
        return ca.Function(f"{self.name}_y", [self.x, self.u], [expr], ["x", "u"], ["y"])

    def output_labels(self, names: list[str] | None = None) -> list[str]:
        """Scalar labels of the stacked outputs of :meth:`output_function`."""
        names = list(self.outputs) if names is None else list(names)
        labels = []
        for n in names:
            k = int(self.outputs[n].numel())
            labels += [n] if k == 1 else [f"{n}[{i}]" for i in range(k)]
        return labels

    # -- numeric helpers ------------------------------------------------------------
    def _xu(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float).reshape(-1)
        u = np.zeros(self.nu) if u is None else np.asarray(u, dtype=float).reshape(-1)
        if x.size != self.nx:
            raise InputError(f"system {self.name!r}: state has {x.size} entries, expected "
                             f"{self.nx}")
        if u.size != self.nu:
            raise InputError(f"system {self.name!r}: input has {u.size} entries, expected "
                             f"{self.nu} ({', '.join(self.input_names)})")
        return x, u

    def rhs(self, x, u=None) -> np.ndarray:
        """State derivative f(x, u) as a numpy array."""
        x, u = self._xu(x, u)
        return np.asarray(self.f(x, u)).reshape(-1)

    def output(self, name: str, x, u=None) -> np.ndarray:
        """Value of output ``name`` at (x, u)."""
        x, u = self._xu(x, u)
        return np.asarray(self.output_function([name])(x, u)).reshape(-1)

    def stored_energy(self, x) -> float:
        """Stored energy H(x) [J]."""
        return float(self.energy_function(np.asarray(x, dtype=float).reshape(-1)))

    def power_balance(self, x, u=None) -> tuple[float, float, float]:
        """(dH/dt, supplied, dissipated) at (x, u) [W]."""
        x, u = self._xu(x, u)
        dh, sup, dis = self.power_function(x, u)
        return float(dh), float(sup), float(dis)

    def zero_state(self) -> np.ndarray:
        """The all-zero state vector."""
        return np.zeros(self.nx)

    # -- equilibrium and linearisation ----------------------------------------------
    def equilibrium(self, x_guess, u=None, free: list[str] | None = None,
                    tol: float = 1e-10) -> np.ndarray:
        """Find x with f(x, u) = 0, solving for the ``free`` states (default: all).

        States not in ``free`` keep their value from ``x_guess``; the equations solved
        are the derivatives of the free states (a square Newton problem).

        Parameters
        ----------
        x_guess : array
            Initial guess (and fixed values of the non-free states).
        u : array, optional
            Constant input (default zero).
        free : list of str, optional
            Names of the states to solve for.
        tol : float
            Tolerance on the residual norm of the free derivatives (state units / s).

        Raises
        ------
        EquilibriumError
            If Newton's method does not converge; the message gives the residual.
        """
        x0, u0 = self._xu(x_guess, u)
        idx = list(range(self.nx)) if free is None else [self.state_index(n) for n in free]
        z = ca.SX.sym("z", len(idx))
        xs = ca.SX(x0)
        for k, i in enumerate(idx):
            xs[i] = z[k]
        res = ca.substitute(self.xdot[idx], self.x, xs)
        res = ca.substitute(res, self.u, ca.DM(u0))
        g = ca.Function("g", [z], [res])
        jac = ca.Function("J", [z], [ca.jacobian(res, z)])
        zk = x0[idx].copy()
        r = np.asarray(g(zk)).reshape(-1)
        for _ in range(100):
            if np.linalg.norm(r) <= tol:
                break
            jk = np.asarray(jac(zk))
            step = np.linalg.lstsq(jk, -r, rcond=None)[0]
            alpha = 1.0
            while alpha > 1e-6:
                trial = zk + alpha * step
                rt = np.asarray(g(trial)).reshape(-1)
                if np.linalg.norm(rt) < np.linalg.norm(r):
                    break
                alpha *= 0.5
            zk, r = trial, rt
        if not np.linalg.norm(r) <= tol * 10:
            worst = idx[int(np.argmax(np.abs(r)))]
            raise EquilibriumError(
                f"system {self.name!r}: no equilibrium found, residual {np.linalg.norm(r):.3g}"
                f" (largest in d/dt {self.state_names[worst]})")
        x = x0.copy()
        x[idx] = zk
        return x

    def linearize(self, x0, u0=None, outputs: list[str] | None = None):
        """Linearise at (x0, u0) and return a named ``control.StateSpace``.

        Parameters
        ----------
        x0, u0 : array
            Operating point (u0 defaults to zero). It need not be an equilibrium; the
            drift f(x0, u0) is then dropped (a local model of the deviations).
        outputs : list of str, optional
            Output names (see :attr:`outputs`); default: all states.

        Returns
        -------
        control.StateSpace
            With ``states``, ``inputs`` and ``outputs`` named after the model (python-control
            reserves '.', so ``"actuator.V[0]"`` becomes ``"actuator:V[0]"``).
        """
        import control

        x0, u0 = self._xu(x0, u0)
        if outputs is None:
            y = self.x
            labels = list(self.state_names)
        else:
            y = ca.vertcat(*[ca.vec(self.outputs[n]) for n in outputs])
            labels = self.output_labels(outputs)
        fun = ca.Function("lin", [self.x, self.u],
                          [ca.jacobian(self.xdot, self.x), ca.jacobian(self.xdot, self.u),
                           ca.jacobian(y, self.x), ca.jacobian(y, self.u)])
        a, b, c, d = (np.asarray(m, dtype=float) for m in fun(x0, u0))
        if self.nu == 0:
            b = np.zeros((self.nx, 1))
            d = np.zeros((c.shape[0], 1))
            inputs = ["none"]
        else:
            inputs = list(self.input_names)
        def label(names):   # python-control reserves '.', so "comp.state" -> "comp:state"
            return [n.replace(".", ":") for n in names]

        return control.ss(a, b, c, d, states=label(self.state_names), inputs=label(inputs),
                          outputs=label(labels), name=self.name)
