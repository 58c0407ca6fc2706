"""The OCP itself: :func:`plan_optimal`, optimal voltages for the end effector to follow
the reference on the elastic robot (section 1.2.2, Figs. 1.2, 1.3).

It puts the pieces of the package together: the reference (:mod:`.reference`) and the
model (:mod:`.models`), the warm start by inverse dynamics (:mod:`.feedforward`), the path
constraints (:mod:`.constraints`), one transcription (:mod:`.collocation`,
:mod:`.shooting`), the objective and the IPOPT solve (:mod:`.nlp`), the diagnosis of a
failure (:mod:`.diagnosis`) and the result (:mod:`.result`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import casadi as ca
import numpy as np

from ...cores import available_cores
from ...errors import InputError
from ...models.system import System
from ...results import Status
from .collocation import Collocation
from .constraints import path_groups
from .diagnosis import check_initial_state, diagnose_failure
from .feedforward import drive_time_scale, feedforward
from .grid import dense_grid, hold_function, interval_means
from .models import drive_limits, ocp_model
from .nlp import effort_residuals, progress_callback, solve_ipopt, state_scales
from .reference import TrackingReference, as_reference
from .result import OcpResult
from .settings import OcpSettings
from .shooting import MultipleShooting
from .stage import Stage
from .statemap import depends
from .transcription import Transcription

__all__ = ["plan_optimal", "transcription_for"]


def transcription_for(settings: OcpSettings) -> Transcription:
    """The transcription object ``settings.method`` names, with its options."""
    if settings.method == "collocation":
        return Collocation(degree=settings.degree, scheme=settings.scheme)
    return MultipleShooting(integrator=settings.integrator, substeps=settings.substeps,
                            degree=settings.degree, scheme=settings.scheme)


def plan_optimal(reference, settings: OcpSettings | None = None, *, plan=None,
                 window: tuple[float, float] | None = None, system: System | None = None,
                 x0=None, initial_guess: OcpResult | None = None,
                 progress: Callable[[int, float, float], None] | bool | None = None,
                 **options) -> OcpResult:
    """Optimal voltages for the end effector to follow the reference on the elastic robot.

    The problem (one interval of the grid ``0 = t_0 < ... < t_N = T`` per input sample)::

        minimise   w_p (1/T) int |ee - ee_ref|^2 dt / tol_p^2           path deviation
                 + |ee(T) - ee_ref(T)|^2 / tol_p^2                       target
                 + (|qd(T) - qd_ref(T)|^2 + |s(T)|^2) / tol_w^2           residual vibration
                 + w_q (1/T) int |q - q_plan|^2 dt / tol_q^2              redundancy
                 + w_u (1/T) int |V / V_max|^2 dt                        effort
                 [+ w_T T / T_ref                                         free final time]
        subject to x' = f(x, V) (the System, eq. (2.40)), x(0) = x_0,
                   |V| <= V_max, |i| <= i_max, q_min <= q <= q_max, F_1, F_2 >= 0,
                   distance(link segment, repulsive sphere) >= radius + safety,
                   distance(frame origin, plane) >= safety,
                   [|ee(T) - ee_ref(T)| <= target_tolerance].

    Parameters
    ----------
    reference : Scenario or TrackingReference
        The task; a scenario is turned into a reference by
        :func:`~.reference.tracking_reference` with ``plan`` and ``window`` (its robot
        is the plan's Robot object).
    settings : OcpSettings, optional
        Every option of the transcription and the solver (:class:`~.settings.OcpSettings`;
        its attributes document them: ``method``, ``intervals``, ``hold``, ``hessian``,
        ``weights``, limits, ...).
    plan : KinematicPlan, optional
        Joint trajectory for the warm start (default ``plan_kinematic(scenario)``).
    window : (float, float), optional
        Part of the scenario's plan to optimise [s].
    system : System, optional
        Model to plan on (default :func:`~.models.ocp_model` of the reference's Robot
        object, with ``settings.cable``).
    x0 : array_like, optional
        Initial state (default: the state of the inverse dynamics at t = 0: on the plan's
        first configuration, the cables loaded by gravity).
    initial_guess : OcpResult, optional
        A previous solution on the same model to start from (states and voltages
        interpolated to this grid) instead of the inverse dynamics of the joint plan.
    progress : callable or bool, optional
        ``progress(iteration, objective, infeasibility)`` at every IPOPT iteration;
        ``True`` prints a line per iteration.
    **options
        Any attribute of :class:`~.settings.OcpSettings` by name (``method=``,
        ``intervals=``, ``hold=``, ``voltage_max=`` ...), overriding ``settings``.

    Returns
    -------
    OcpResult
        Its ``reference`` is the (slowed-down) reference planned for.

    Raises
    ------
    InputError
        An unknown or invalid option, a reference for another joint count.
    OcpError
        If IPOPT does not converge or the problem is infeasible: its return status and
        the constraints most violated at the last iterate, named (e.g. ``"obstacle 'pipe'
        on link 3 at t = 1.2 s violated by 0.12 m"``). Also raised before solving when
        the fixed initial state violates a constraint.

    Examples
    --------
    >>> from cdhr_design.trajectory import load_scenario
    >>> res = plan_optimal(load_scenario("manhole_inspection"))  # doctest: +SKIP
    >>> res.solver_status, res.rms_deviation < 1e-3  # doctest: +SKIP
    ('Solve_Succeeded', True)
    """
    cfg = (settings or OcpSettings()).with_(**options)
    threads = available_cores() if cfg.threads is None else int(cfg.threads)
    t_build = time.perf_counter()
    ref = as_reference(reference, plan, window)
    system = ocp_model(ref.robot, cfg.cable) if system is None else system
    time_scale = cfg.time_scale
    if time_scale == "auto":
        time_scale = 1.0 if "cables" not in system.component_states else \
            drive_time_scale(ref, system, voltage_fraction=cfg.voltage_fraction)
    if float(time_scale) != 1.0:
        ref = ref.time_scaled(float(time_scale))
    robot = system.robot_model.robot
    if ref.n_joints != robot.n_joints:
        raise InputError(f"reference has {ref.n_joints} joints, robot {robot.name!r} "
                         f"{robot.n_joints}")
    w = cfg.weights
    vmax, imax = drive_limits(robot, cfg.voltage_max, cfg.current_max)
    nx, nu, n_int, hold = system.nx, system.nu, int(cfg.intervals), cfg.hold
    t_ref = ref.duration
    h_ref = t_ref / n_int
    nodes = np.arange(n_int + 1) * h_ref

    dense, x_ff, u_guess, x_init, ff_peak = _warm_start(system, ref, cfg, nodes, vmax, x0,
                                                       initial_guess)

    def interp(tt):
        return np.array([np.interp(tt, dense, x_ff[:, i]) for i in range(nx)])

    sx = state_scales(system, x_init, vmax, imax)
    pe, ve = ref.ee_at(nodes)
    qn, qdn, _ = ref.joints_at(nodes)
    refdata = np.vstack([pe[:-1].T, (ve[:-1] * h_ref).T, pe[1:].T, (ve[1:] * h_ref).T,
                         qn[:-1].T, (qdn[:-1] * h_ref).T, qn[1:].T, (qdn[1:] * h_ref).T])
    stage = Stage(system, ref, w)
    groups = path_groups(system, ref, vmax, imax)
    check_initial_state(system, groups, x_init)

    # --- the NLP ---------------------------------------------------------------------
    opti = ca.Opti()
    xs_var = opti.variable(nx, n_int + 1)
    nus = n_int if hold == "zero" else n_int + 1
    us_var = opti.variable(nu, nus)
    xm = ca.repmat(ca.DM(sx), 1, n_int + 1) * xs_var
    um = ca.repmat(ca.DM(vmax), 1, nus) * us_var
    u_start, u_end = (um, um) if hold == "zero" else (um[:, :-1], um[:, 1:])
    if cfg.free_time:
        ts_var = opti.variable()
        opti.subject_to(opti.bounded(cfg.time_bounds[0], ts_var, cfg.time_bounds[1]))
        opti.set_initial(ts_var, 1.0)
        t_final = t_ref * ts_var
        hrow = ca.repmat(t_final / n_int, 1, n_int)
    else:
        ts_var = None
        t_final = t_ref
        hrow = ca.DM.ones(1, n_int) * h_ref
    opti.subject_to(xs_var[:, 0] == x_init / sx)
    opti.subject_to(opti.bounded(-1, us_var, 1))
    tr = transcription_for(cfg).transcribe(opti, stage, sx, xm, u_start, u_end, hrow,
                                           refdata, threads)
    continuity = (xm[:, 1:] - tr.x_end) / ca.repmat(ca.DM(sx), 1, n_int)
    opti.subject_to(ca.vec(continuity) == 0)
    defect_exprs = tr.defects + [("continuity", continuity, 1)]

    # path constraints: state-only ones at the nodes 1..N (node 0 is fixed and checked
    # above), the others at both ends of every interval with that interval's input
    path_terms = []
    for g in groups:
        fun = ca.Function("margin", [system.x, system.u], [g.expr / ca.DM(g.scale)])
        at = [(xm[:, :-1], u_start, 0), (xm[:, 1:], u_end, 1)] \
            if depends(g.expr, system.u) else [(xm[:, 1:], u_end, 1)]
        if hold == "linear" and len(at) == 2:   # the same (x, u) at both ends: once
            at = [(xm, um, 0)]
        for xa, ua, shift in at:
            val = fun.map(xa.shape[1])(xa, ua)
            opti.subject_to(ca.vec(val) >= 0)
            path_terms.append((g, val, shift))

    # objective as residuals: J = |r|^2 (+ w_T T / T_ref)
    ee_t, qd_t, stretch_t = stage.terminal(xm[:, n_int])
    err_t = ee_t - ca.DM(pe[-1])
    qd_target = ca.DM(qdn[-1]) * (t_ref / t_final) if cfg.free_time else ca.DM(qdn[-1])
    if cfg.target_tolerance is not None:
        opti.subject_to(ca.dot(err_t, err_t) <= float(cfg.target_tolerance) ** 2)
    residuals = ca.vertcat(ca.vec(tr.path_residuals) / math.sqrt(n_int),
                           err_t / w.path_tolerance,
                           (qd_t - qd_target) / w.rate_tolerance,
                           stretch_t / w.rate_tolerance,
                           *effort_residuals(us_var, w.effort, n_int, nu, hold))
    objective = ca.sumsqr(residuals)
    if cfg.free_time:
        objective = objective + w.time * ts_var
    opti.minimize(objective)
    opti.set_initial(xs_var, interp(nodes) / sx[:, None])
    opti.set_initial(us_var, u_guess / vmax[:, None])
    tr.initialise(opti, interp, nodes, h_ref)
    cb = progress_callback(progress, opti)
    if cb is not None:
        opti.callback(cb)
    build_time = time.perf_counter() - t_build
    t_solve = time.perf_counter()
    ok, sol, stats, status, used = solve_ipopt(opti, residuals, cfg)
    solve_time = time.perf_counter() - t_solve
    value = sol.value if ok else opti.debug.value
    if not ok:
        raise diagnose_failure(status, stats, value, path_terms, defect_exprs, system,
                               h_ref if not cfg.free_time else None, err_t,
                               cfg.target_tolerance, vmax, us_var, ff_peak)
    xv = np.asarray(value(xm), float).T.reshape(n_int + 1, nx)
    uv = np.asarray(value(um), float).reshape(nu, nus).T
    if hold == "zero":
        uv = np.vstack([uv, uv[-1:]])
    tf = float(value(t_final)) if cfg.free_time else t_ref
    ee = np.asarray(stage.ee.map(n_int + 1)(xv.T), float).T
    dev = np.linalg.norm(ee - pe, axis=1)
    worst = 0.0
    for _g, val, _shift in path_terms:
        worst = max(worst, float(np.max(-np.asarray(value(val)), initial=0.0)))
    iters = stats.get("iterations", {})
    return OcpResult(
        t=np.arange(n_int + 1) * tf / n_int, x=xv, u=uv, hold=hold, ee=ee, ee_ref=pe,
        deviation=dev, objective=float(value(objective)),
        status=Status.SOLVED if status == "Solve_Succeeded" else Status.SOLVED_INACCURATE,
        solver_status=status, iterations=int(stats.get("iter_count", 0)),
        time_s=solve_time, method=f"{tr.label}, {' then '.join(used)} Hessian",
        state_names=system.state_names, input_names=system.input_names,
        build_time_s=build_time, final_time=tf, max_constraint_violation=worst,
        model=system, reference=ref,
        history={"obj": list(iters.get("obj", [])), "inf_pr": list(iters.get("inf_pr", [])),
                 "timings": {k: float(v) for k, v in stats.items() if k.startswith("t_wall")}})


def _warm_start(system: System, ref: TrackingReference, cfg: OcpSettings, nodes, vmax, x0,
                initial_guess):
    """Initial guess: (dense times [s], states there, (nu, N or N+1) voltages [V] on the
    grid, the initial state, the inverse dynamics' peak voltages [V] or None)."""
    nx, nu = system.nx, system.nu
    t_ref, n_int = ref.duration, len(nodes) - 1
    h_ref = t_ref / n_int
    if initial_guess is not None:
        if initial_guess.state_names != system.state_names:
            raise InputError("initial_guess was solved on another model")
        g_t = initial_guess.t * (t_ref / initial_guess.final_time)
        dense = np.linspace(0.0, t_ref, 16 * max(n_int, len(initial_guess.u)) + 1)
        x_ff = np.array([np.interp(dense, g_t, initial_guess.x[:, i])
                         for i in range(nx)]).T
        u_ff = initial_guess.inputs(dense * initial_guess.final_time / t_ref)
    else:   # the model's inverse dynamics of the joint plan on a fine grid
        dense = dense_grid(ref, n_int)
        qs, qds, _ = ref.joints_at(dense)
        x_ff, u_ff = feedforward(system, dense, qs, qds)
    x_init = x_ff[0] if x0 is None else np.asarray(x0, float).reshape(-1)
    ff_peak = np.max(np.abs(u_ff), axis=0) if initial_guess is None else None
    if cfg.hold == "zero":
        u_guess = interval_means(dense, u_ff, nodes)
    else:
        u_guess = np.array([np.interp(nodes, dense, u_ff[:, i]) for i in range(nu)])
    u_guess = np.clip(u_guess, -0.99 * vmax[:, None], 0.99 * vmax[:, None])
    if initial_guess is None and cfg.warm_start == "simulate":
        # states consistent with the inputs: the model run open loop with them
        from ...simulation import simulate

        sampled = hold_function(nodes, u_guess.T, cfg.hold)
        run = simulate(system, t_ref, x0=x_init, rate=16 / h_ref, outputs=[],
                       inputs=sampled, rtol=1e-6, atol=1e-9)
        dense, x_ff = run.t, run.x
    return dense, x_ff, u_guess, x_init, ff_peak
