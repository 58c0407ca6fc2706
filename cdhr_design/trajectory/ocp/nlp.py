"""The NLP pieces of the OCP: the state scaling from the robot's physical limits, the
effort residuals, the Gauss-Newton Hessian, the progress callback and the IPOPT solve
with the "auto" Hessian strategy."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...models.routing import jacobian_for
from ...models.system import System
from .settings import GAUSS_NEWTON_ITERATIONS, MUMPS_ORDERING, OcpSettings
from .statemap import cable_groups, solve_for, state_rows

__all__ = ["effort_residuals", "gauss_newton_hessian", "progress_callback", "solve_ipopt",
           "state_scales"]


def state_scales(system: System, x0: np.ndarray, vmax, imax) -> np.ndarray:
    """Characteristic magnitude of every state, from the robot's physical limits: 1 rad for
    angles; the momentum of the no-load joint speed at V_max; the cable strain of a force
    difference 2 T_p (one cable slack); the motor momentum of the no-load speed; the flux
    linkage of i_max."""
    robot = system.robot_model.robot
    out = system.outputs
    sx = np.ones(system.nx)
    x = np.asarray(x0, float)
    u = np.zeros(system.nu)
    m = robot.motor
    w0 = np.asarray(vmax, float) / np.asarray(m.torque_constant, float)     # no-load speed
    q0 = x[state_rows(system, "chain.q[")]
    jl = np.asarray(jacobian_for(robot)(q0), float)
    qd_char = np.asarray(robot.transmission_ratio, float) * w0 / np.abs(np.diag(jl))
    mass = system.robot_model.chain.mass_matrix(q0)
    for k, i in enumerate(state_rows(system, "chain.p[")):
        sx[i] = abs(mass[k, k]) * qd_char[k]

    def gain(expr, idx):
        fun = ca.Function("g", [system.x, system.u], [ca.jacobian(expr, system.x[idx])])
        return abs(float(fun(x, u)))

    for k, i in enumerate(state_rows(system, "actuator.p_m[")):
        sx[i] = w0[k] / gain(out["actuator.speed"][k], i)
    for k, i in enumerate(state_rows(system, "actuator.p_e[")):
        sx[i] = imax[k] / gain(out["actuator.current"][k], i)
    if "cables" in system.component_states:
        force, other = cable_groups(system)
        tp = np.asarray(robot.cables.preload, float)
        for i in force:
            k = int(system.state_names[i].split("[")[1].rstrip("]"))
            sx[i] = 2 * max(tp[k], 1.0) / gain(out["cables.dF"][k], i)
        if other:
            probe = np.zeros((1, system.nx))
            probe[0, force] = sx[force]
            expr = ca.vertcat(*[system.xdot[i] for i in other])
            solve_for(system, expr, probe, np.zeros((1, system.nu)), 0.0, states=other)
            sx[other] = np.maximum(np.abs(probe[0, other]), 1e-6 * sx[force].min())
    return sx


def effort_residuals(us, weight: float, n_int: int, nu: int, hold: str) -> list:
    """Residuals whose squared norm is weight x the mean of |V / V_max|^2 over time."""
    if hold == "zero":
        return [math.sqrt(weight / (n_int * nu)) * ca.vec(us)]
    mid = (us[:, :-1] + us[:, 1:]) / 2
    slope = us[:, 1:] - us[:, :-1]
    return [math.sqrt(weight / (n_int * nu)) * ca.vec(mid),
            math.sqrt(weight / (12 * n_int * nu)) * ca.vec(slope)]


def gauss_newton_hessian(opti: ca.Opti, residuals) -> ca.Function:
    """IPOPT's ``hess_lag`` for J = |r|^2: 2 J_r^T J_r, the constraint curvature left out."""
    lam_f = ca.MX.sym("lam_f")
    jr = ca.jacobian(residuals, opti.x)
    return ca.Function("hess_lag", [opti.x, opti.p, lam_f, opti.lam_g],
                       [ca.triu(2 * lam_f * ca.mtimes(jr.T, jr))],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def progress_callback(progress, opti: ca.Opti):
    """IPOPT iteration callback for ``progress`` (a callable (iteration, objective,
    infeasibility) or ``True`` to print a line per iteration); None for none."""
    if progress is None or progress is False:
        return None
    report = (lambda i, f, inf: print(f"  ipopt iter {i:4d}  objective {f:.6e}  "
                                      f"infeasibility {inf:.3e}", flush=True)) \
        if progress is True else progress
    lbg = ubg = None

    def callback(i):
        nonlocal lbg, ubg
        if lbg is None:
            lbg = np.asarray(opti.debug.value(opti.lbg), float).ravel()
            ubg = np.asarray(opti.debug.value(opti.ubg), float).ravel()
        g = np.asarray(opti.debug.value(opti.g), float).ravel()
        inf = float(np.max(np.maximum(0.0, np.maximum(lbg - g, g - ubg)), initial=0.0))
        report(int(i), float(opti.debug.value(opti.f)), inf)

    return callback


def solve_ipopt(opti: ca.Opti, residuals, settings: OcpSettings):
    """Solve ``opti`` with IPOPT; ``residuals`` are the objective's (for the Gauss-Newton
    Hessian). ``settings.hessian == "auto"``: Gauss-Newton for up to
    :data:`~.settings.GAUSS_NEWTON_ITERATIONS` iterations, then the exact Hessian from
    the same initial guess.

    Returns
    -------
    ok : bool
        IPOPT returned ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``.
    sol : casadi.OptiSol or None
    stats : dict
        IPOPT's statistics of the last try, ``iter_count`` summed over the tries.
    status : str
        IPOPT's return status.
    used : list of str
        The Hessians tried, in order.
    """
    max_iter = int(settings.max_iter)
    tries = [("gauss-newton", min(max_iter, GAUSS_NEWTON_ITERATIONS)), ("exact", max_iter)] \
        if settings.hessian == "auto" else [(settings.hessian, max_iter)]
    used, total_iter = [], 0
    sol, ok, stats, status = None, False, {}, "unknown"
    for kind, iters in tries:
        opts = {"expand": False, "print_time": False, "ipopt.print_level": 0,
                "ipopt.sb": "yes", "ipopt.max_iter": iters, "ipopt.tol": float(settings.tol),
                "ipopt.linear_solver": "mumps", "ipopt.mu_strategy": "adaptive",
                "ipopt.mumps_pivot_order": MUMPS_ORDERING}
        if kind == "gauss-newton":
            opts["hess_lag"] = gauss_newton_hessian(opti, residuals)
        else:
            opts["ipopt.hessian_approximation"] = kind
        opti.solver("ipopt", opts)
        try:
            sol = opti.solve()
            ok = True
        except RuntimeError:
            sol, ok = None, False
        stats = opti.stats()
        status = str(stats.get("return_status", "unknown"))
        ok = ok and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        used.append(kind)
        total_iter += int(stats.get("iter_count", 0))
        if ok:
            break
    return ok, sol, dict(stats, iter_count=total_iter), status, used
