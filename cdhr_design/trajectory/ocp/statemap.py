"""States of the robot models as the OCP handles them: solving the model's own equations
for some states (Newton's method, batched over samples), the state groups (joint,
actuator, cable force), and :func:`map_state`, a state of one model variant expressed in
another."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...errors import ModelError
from ...models.system import System

__all__ = ["batched", "cable_groups", "depends", "map_state", "solve_for", "state_rows"]


def batched(fun: ca.Function, k: int, *args) -> list[np.ndarray]:
    """Evaluate ``fun`` on k columns of each argument; outputs as (k, rows, cols)."""
    outs = fun.map(k)(*args)
    outs = outs if isinstance(outs, tuple) else (outs,)
    res = []
    for o, j in zip(outs, range(fun.n_out()), strict=True):
        rows, cols = fun.size1_out(j), fun.size2_out(j)
        res.append(np.asarray(o, float).reshape(rows, k, cols).transpose(1, 0, 2))
    return res


def solve_for(system: System, expr: ca.SX, x: np.ndarray, u: np.ndarray, target,
               *, states: Sequence[int] = (), inputs: bool = False,
               iterations: int = 8) -> None:
    """Set ``x[:, states]`` (or ``u``) in place so that ``expr(x, u) == target`` at every
    sample (Newton's method; one step when ``expr`` is affine in the unknowns)."""
    k = x.shape[0]
    unknown = system.u if inputs else ca.vertcat(*[system.x[i] for i in states])
    fun = ca.Function("solve_for", [system.x, system.u], [expr, ca.jacobian(expr, unknown)])
    target = np.broadcast_to(np.asarray(target, float), (k, expr.numel()))
    for _ in range(iterations):
        r, jac = batched(fun, k, x.T, u.T)
        res = r[:, :, 0] - target
        if np.max(np.abs(res), initial=0.0) <= 1e-12 * (1 + np.max(np.abs(target),
                                                                      initial=0.0)):
            return
        step = np.linalg.lstsq if jac.shape[1] != jac.shape[2] else None
        if step is None:
            delta = np.linalg.solve(jac, res[..., None])[..., 0]
        else:
            delta = np.stack([np.linalg.lstsq(jk, rk, rcond=None)[0]
                              for jk, rk in zip(jac, res, strict=True)])
        if inputs:
            u -= delta
        else:
            x[:, list(states)] -= delta


def state_rows(system: System, prefix: str) -> list[int]:
    """Indices of the states whose names start with ``prefix``."""
    return [i for i, n in enumerate(system.state_names) if n.startswith(prefix)]


def depends(expr: ca.SX, sym: ca.SX) -> bool:
    """``expr`` depends on ``sym`` (structurally)."""
    return bool(ca.depends_on(expr, sym))


def cable_groups(system: System) -> tuple[list[int], list[int]]:
    """Cable states that carry the force on the chain, and the other cable states."""
    cab = state_rows(system, "cables.")
    prow = ca.vertcat(*[system.xdot[i] for i in state_rows(system, "chain.p[")])
    force = [i for i in cab if depends(prow, system.x[i])]
    return force, [i for i in cab if i not in force]


def map_state(x_from, system_from: System, system_to: System, u_from=None) -> np.ndarray:
    """A state of ``system_from`` expressed in ``system_to`` (another variant of the same
    robot): states of the same name are copied; a missing current state (full motor) is
    set to the current of ``system_from`` at (x, u); missing cable states carry the same
    cable forces, the rest of them (four-element retarded strain) at their steady value.

    Parameters
    ----------
    x_from : array_like
        (nx_from,) state.
    system_from, system_to : System
    u_from : array_like, optional
        Input of ``system_from`` [V] (for the current; default zero).

    Returns
    -------
    numpy.ndarray
        (nx_to,) state.
    """
    x_from = np.asarray(x_from, float).reshape(-1)
    u_from = np.zeros(system_from.nu) if u_from is None else np.asarray(u_from, float)
    x = np.zeros((1, system_to.nx))
    u = np.zeros((1, system_to.nu))
    missing = []
    for i, name in enumerate(system_to.state_names):
        if name in system_from.state_names:
            x[0, i] = x_from[system_from.state_index(name)]
        else:
            missing.append(i)
    if not missing:
        return x[0]
    force, other = cable_groups(system_to) if "cables" in system_to.component_states \
        else ([], [])
    need_force = [i for i in force if i in missing]
    if need_force:
        df = system_from.output("cables.dF", x_from, u_from)
        solve_for(system_to, system_to.outputs["cables.dF"], x, u, df, states=need_force)
    need_other = [i for i in other if i in missing]
    if need_other:
        expr = ca.vertcat(*[system_to.xdot[i] for i in need_other])
        solve_for(system_to, expr, x, u, 0.0, states=need_other)
    ipe = [i for i in state_rows(system_to, "actuator.p_e[") if i in missing]
    if ipe:
        cur = system_from.output("actuator.current", x_from, u_from)
        solve_for(system_to, system_to.outputs["actuator.current"], x, u, cur, states=ipe)
    done = set(need_force) | set(need_other) | set(ipe)
    left = [system_to.state_names[i] for i in missing if i not in done]
    if left:
        raise ModelError(f"cannot map the state of {system_from.name!r} to states "
                         f"{', '.join(left)}")
    return x[0]
