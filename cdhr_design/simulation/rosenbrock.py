"""Fixed-step Rosenbrock integration of a System, as one CasADi SX expression per step.

A control period of a sampled-data run (5 ms at 200 Hz) is integrated with ``substeps``
steps of a linearly implicit Rosenbrock method: the Jacobian of the model is evaluated
once per step, the stage equations are linear, and everything -- model, Jacobian,
factorisation, stages -- is a single flat SX function (compiled: four C functions,
:func:`_compiled_increment`).  No adaptive step control and no restart: the cost per
control period is fixed, which is what makes thousands of closed-loop runs affordable
(CVODES restarts at every sample instant, where the held input changes, and then creeps
up from a tiny first step).

The method is RODAS3 (Sandu, Verwer, Blom, Spee, Carmichael, Potra, "Benchmarking stiff
ODE solvers for atmospheric chemistry problems II: Rosenbrock solvers", Atmospheric
Environment 31, 1997): four stages, order 3, stiffly accurate and L-stable, so the fast
electrical and driver modes (|lambda| ~ 1e4 1/s against h = 1 ms) are damped out instead
of ringing, while the lightly damped cable-link modes (<= 200 rad/s, h lambda <= 0.2)
are followed to third order.  The form (Hairer & Wanner, Solving ODEs II, IV.7) is

    G = I / (h gamma) - J(x_0),   G k_i = f(x_0 + sum_j a_ij k_j) + sum_j c_ij k_j / h,
    x_1 = x_0 + sum_i m_i k_i.

Across the switches of the model (Karnopp friction's stick band, the driver's voltage
clip) the Jacobian is that of the branch at the step's start and the order drops
locally; :func:`~cdhr_design.simulation.simulate.simulate` with ``method="rodas3"``
lets any run be compared with CVODES at tight tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..models.system import System
from .errors import SimulationInputError
from .memo import ModelMemo


@dataclass(frozen=True)
class RosenbrockTableau:
    """Coefficients of a Rosenbrock method in the form of the module docstring."""

    name: str
    order: int
    gamma: float
    a: tuple[tuple[float, ...], ...]      # strictly lower triangular, row i: a_i1..a_i,i-1
    c: tuple[tuple[float, ...], ...]
    m: tuple[float, ...]

    @property
    def stages(self) -> int:
        """Number of stages."""
        return len(self.m)


#: RODAS3 (Sandu et al. 1997): 4 stages, order 3, L-stable, stiffly accurate
RODAS3 = RosenbrockTableau(
    name="RODAS3", order=3, gamma=0.5,
    a=((), (0.0,), (2.0, 0.0), (2.0, 0.0, 1.0)),
    c=((), (4.0,), (1.0, -1.0), (1.0, -1.0, -8.0 / 3.0)),
    m=(2.0, 0.0, 1.0, 1.0))


def _lu_factor(G: ca.SX) -> tuple[list[list[ca.SX]], list[list[bool]]]:
    """One symbolic LU factorisation of G: the entries of L (strictly below the diagonal,
    unit diagonal implied) and U (on and above it) in one table, and its pattern.

    Doolittle without pivoting, on the SX entries: structural zeros stay zeros, so the
    factors keep the sparsity of the model (3.7k instructions per step on the two-link
    rig against 10.6k for a dense QR).  No pivoting is safe here because
    G = I/(h gamma) - J has large diagonal entries wherever J is stiff (J_ii << 0 for the
    electrical and driver states) and 1/(h gamma) elsewhere; the tests compare every step
    with CVODES.
    """
    n = G.shape[0]
    a = [[G[i, j] for j in range(n)] for i in range(n)]
    nz = [[not ca.is_equal(a[i][j], 0) for j in range(n)] for i in range(n)]
    for k in range(n):
        for i in range(k + 1, n):
            if not nz[i][k]:
                continue
            a[i][k] = a[i][k] / a[k][k]
            for j in range(k + 1, n):
                if nz[k][j]:
                    a[i][j] = a[i][j] - a[i][k] * a[k][j]
                    nz[i][j] = True
    return a, nz


def _lu_substitute(a, nz, b) -> ca.SX:
    """G^-1 b from the factors of :func:`_lu_factor` (forward, then back substitution)."""
    n = len(a)
    y = [b[i] for i in range(n)]
    for i in range(n):
        for j in range(i):
            if nz[i][j]:
                y[i] = y[i] - a[i][j] * y[j]
    x = [None] * n
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for j in range(i + 1, n):
            if nz[i][j]:
                acc = acc - a[i][j] * x[j]
        x[i] = acc / a[i][i]
    return ca.vertcat(*x)


def _lu_solver(G: ca.SX):
    """b -> G^-1 b from one symbolic LU factorisation of G (:func:`_lu_factor`), shared
    by all stages."""
    a, nz = _lu_factor(G)
    return lambda b: _lu_substitute(a, nz, b)


def rosenbrock_increment(f, jac, z: ca.SX, h: float | ca.SX,
                         tableau: RosenbrockTableau = RODAS3) -> ca.SX:
    """One Rosenbrock step of z' = f(z) from ``z`` with step ``h`` [s], as SX expressions.

    ``f`` and ``jac`` map an SX vector to f(z) and its Jacobian (autonomous form: a
    time-dependent right-hand side takes time as an extra state)."""
    nz = z.shape[0]
    G = ca.SX.eye(nz) / (h * tableau.gamma) - jac(z)
    return _stages(f, _lu_solver(ca.densify(G)), z, h, tableau)


def _stages(f, solve, z, h, tableau: RosenbrockTableau, f_z=None):
    """x_1 of the module docstring's stages, SX or MX alike: ``f`` the right-hand side,
    ``solve`` b -> G^-1 b, ``f_z`` f(z) if it is already at hand."""
    nz = z.shape[0]
    zeros = type(z).zeros(nz)
    ks: list = []
    fy = None
    for i in range(tableau.stages):
        a_i, c_i = tableau.a[i], tableau.c[i]
        if i == 0 and f_z is not None:
            fy = f_z
        elif i == 0 or any(a_i):
            y = z + sum((a * k for a, k in zip(a_i, ks, strict=True) if a), zeros)
            fy = f(y)
        # (a stage with all a_ij = 0 reuses f(z))
        rhs_i = fy + sum((c * k for c, k in zip(c_i, ks, strict=True) if c), zeros) / h
        ks.append(solve(rhs_i))
    return z + sum((m * k for m, k in zip(tableau.m, ks, strict=True) if m), zeros)


def _compiled_increment(rhs: ca.SX, z: ca.SX, u: ca.SX, pin: list,
                        tableau: RosenbrockTableau) -> ca.Function:
    """One Rosenbrock step of z' = rhs(z, u, p) compiled (MX ``(z, u, [p,] h) -> z_1``,
    the step h [s] an input): the model with its Jacobian, the factorisation, the model
    alone and the substitutions are four C functions, called as the stages need them.

    The same operations as the flat step of :func:`rosenbrock_increment`, in less code:
    the flat step repeats the model for each stage and the substitutions for each stage,
    and gcc's time grows with the code (the spatial robot's step: 0.9 MB of C and 17 s of
    gcc flat, 6.4 s so; the six-joint arm's 5.0 -> 3.6 s).  The results equal the flat
    step's to round-off (4e-15 relative), not to the last bit: the flat step has G's
    constant entries folded when it is built, here they are computed at run time.
    One library serves every step size, so the validator's refinement to more
    steps per period compiles nothing more."""
    from ..compile_cache import compiled

    nz = z.shape[0]
    jac = ca.jacobian(rhs, z)
    model = ca.Function("increment_fj", [z, u, *pin], [ca.cse(ca.vertcat(rhs, jac.nz[:]))])
    h = ca.SX.sym("h")
    jn = ca.SX.sym("jn", jac.nnz())
    G = ca.densify(ca.SX.eye(nz) / (h * tableau.gamma) - ca.SX(jac.sparsity(), jn))
    a, pattern = _lu_factor(G)
    keep = [(i, j) for i in range(nz) for j in range(nz) if pattern[i][j]]
    factor = ca.Function("increment_lu", [jn, h],
                         [ca.cse(ca.vertcat(*[a[i][j] for i, j in keep]))])
    lu = ca.SX.sym("lu", len(keep))
    at = {ij: k for k, ij in enumerate(keep)}
    entries = [[lu[at[i, j]] if pattern[i][j] else None for j in range(nz)]
               for i in range(nz)]
    b = ca.SX.sym("b", nz)
    subst = ca.Function("increment_solve", [lu, b], [_lu_substitute(entries, pattern, b)])
    alone = ca.Function("increment_f", [z, u, *pin], [ca.cse(rhs)])
    zm, um, hm = ca.MX.sym("z", nz), ca.MX.sym("u", u.shape[0]), ca.MX.sym("h")
    pm = [ca.MX.sym("p", p.shape[0]) for p in pin]
    both = model(zm, um, *pm)
    factors = factor(both[nz:], hm)
    step = _stages(lambda y: alone(y, um, *pm), lambda r: subst(factors, r), zm, hm,
                   tableau, f_z=both[:nz])
    return compiled(ca.Function("increment", [zm, um, *pm, hm], [step]))


def rosenbrock_step(system: System, dt: float, substeps: int = 5, *,
                    tableau: RosenbrockTableau = RODAS3, quadratures: bool = True,
                    compile_c: bool = False) -> ca.Function:
    """One sample period of ``system`` under a held input, by ``substeps`` fixed steps.

    Parameters
    ----------
    system : the assembled model
    dt : sample period [s]
    substeps : Rosenbrock steps per period (step h = dt / substeps)
    tableau : the method (default :data:`RODAS3`)
    quadratures : also integrate the supplied and dissipated power (as two extra states
        of the same method)
    compile_c : compile one step with the system's C compiler
        (:func:`~cdhr_design.compile_cache.compiled`, :func:`_compiled_increment`) and call
        it ``substeps`` times: the library depends on the model alone, so every
        controller, design, step size and run of the same model shares it (3.6 s of gcc
        for the six-joint model, 6.4 s for the spatial robot's)

    Returns
    -------
    casadi.Function
        ``(x [nx], u [nu]) -> (x_next [nx], q [2])`` with q = (supplied, dissipated)
        energy over the period [J] (zeros without ``quadratures``); a system with symbolic
        parameters (``system.parameters``) gets them as a third input ``p``.
    """
    if not (dt > 0 and int(substeps) == substeps and substeps >= 1):
        raise SimulationInputError(f"rosenbrock_step: dt must be > 0 and substeps a positive "
                                   f"integer, got dt={dt!r}, substeps={substeps!r}")
    return _STEPS.get((system,), (float(dt), int(substeps), tableau, bool(quadratures),
                                  bool(compile_c)),
                      lambda: _build_step(system, dt, substeps, tableau, quadratures,
                                          bool(compile_c)))


#: built steps per (system, dt, substeps, tableau, quadratures): the validator, the
#: linearised closed loop and a sweep's replays of one model share one symbolic step
_STEPS = ModelMemo(32)


def _build_step(system: System, dt: float, substeps: int, tableau: RosenbrockTableau,
                quadratures: bool, compile_c: bool = False) -> ca.Function:
    nx = system.nx
    if quadratures:
        z = ca.SX.sym("z", nx + 2)
        rhs = ca.substitute(ca.vertcat(system.xdot, system.supplied, system.dissipation),
                            system.x, z[:nx])
    else:
        z = ca.SX.sym("z", nx)
        rhs = ca.substitute(system.xdot, system.x, z)
    params = system.parameters
    pin = [] if params is None else [params]
    h = float(dt) / int(substeps)
    if compile_c:                   # the compiled step called substeps times (MX calls)
        step = _INCREMENTS.get((system,), (tableau, quadratures),
                               lambda: _compiled_increment(rhs, z, system.u, pin, tableau))
        inc, sym = (lambda zz, uu, *pp: step(zz, uu, *pp, h)), ca.MX
        u = ca.MX.sym("u", system.nu)
        pin = [ca.MX.sym("p", p.shape[0]) for p in pin]
    else:
        f = ca.Function("f", [z, system.u, *pin], [rhs])
        jac = ca.Function("J", [z, system.u, *pin], [ca.jacobian(rhs, z)])
        u = ca.SX.sym("u", system.nu)
        # one step, its common subexpressions merged (~25 % fewer instructions), then
        # inlined ``substeps`` times: the same instructions as merging those of the whole
        # period, in a third of the time (the merge grows faster than the expression)
        inc, sym = ca.Function("increment", [z, u, *pin], [ca.cse(rosenbrock_increment(
            lambda zz: f(zz, u, *pin), lambda zz: jac(zz, u, *pin), z, h, tableau))]), ca.SX
    x0 = sym.sym("x0", nx)
    zk = ca.vertcat(x0, sym.zeros(2)) if quadratures else x0
    for _ in range(int(substeps)):
        zk = inc(zk, u, *pin)
    xf, q = zk[:nx], (zk[nx:] if quadratures else sym.zeros(2))
    return ca.Function("rosenbrock_step", [x0, u, *pin], [xf, q],
                       ["x", "u"] + (["p"] if pin else []), ["xf", "qf"])


#: compiled increments per (system, tableau, quadratures): every step size of a model
#: calls one library
_INCREMENTS = ModelMemo(32)


def stability_function(z: complex | np.ndarray, tableau: RosenbrockTableau = RODAS3):
    """R(z) of the method for y' = lambda y, z = h lambda (|R| < 1: the step damps)."""
    s = tableau.stages
    z = np.asarray(z, dtype=complex)
    A = np.zeros((s, s))
    C = np.zeros((s, s))
    for i in range(s):
        A[i, :i] = tableau.a[i]
        C[i, :i] = tableau.c[i]
    m = np.asarray(tableau.m)
    out = np.empty(z.shape, dtype=complex)
    for idx, zi in np.ndenumerate(z):
        # with h = 1, J = lambda = zi and y0 = 1: (1/gamma - zi) k_i = zi (1 + sum a k) + sum c k
        k = np.zeros(s, dtype=complex)
        for i in range(s):
            k[i] = (zi * (1 + A[i, :i] @ k[:i]) + C[i, :i] @ k[:i]) / (1 / tableau.gamma - zi)
        out[idx] = 1 + m @ k
    return out if out.shape else complex(out)
