"""Whole-arm inner-loop design: decentralised fixed-structure controllers tuned on the
coupled arm at many poses at once (the multi-model problem of future work 6.2).

Chapter 3 designs each joint's force loop on its cable and actuator with the link held.
On the arm the links move, and the cable-link modes (8-28 Hz on the six-joint arm, damped
only by the cables' structural damping) see every force loop's gain at their frequency:
the per-joint designs are unstable together although each meets Table 3.1.

The measured reason decides the method.  The relative interaction of the coupled plant,
E = (G - G_d) G_d^-1 (G the 6x6 coupled plant from the controller outputs to the force
errors, G_d the held-joint plants), reaches |E| ~ 40 already at 6.7 rad/s (the passive
link modes with the motors free) while Table 3.1 needs a loop bandwidth of about
1.8 / t_r = 3.6 rad/s: a small-gain interaction bound on each loop (per-joint H-infinity
with W3 >= |E|) is infeasible by a factor ~10, because it ignores that the closed force
loops themselves move those modes.  So the design works on the coupled closed loop's
eigenvalues directly:

    find K_1..K_n (each fixed order, Tustin-discretised at the controller rate)
    minimise r  subject to
      zeta_min(closed loop of model m with K)       >= zeta_req     every model m
      zeta_min(closed loop of model m with k_s K)   >= 0            (gain-scale margin k_s)
      (Table 3.1 line l of joint i on its held-joint plant) / required <= 1 + r

where the models are the coupled sampled plants (:mod:`cdhr_design.validation.coupled`:
poses of a task and across the joint limits, crossed with the ends of the cable-damping
range), zeta_min the least damping ratio of the continuous equivalents s = ln(lambda)/T of
the closed-loop eigenvalues (oscillatory ones; real ones must lie inside the unit circle).
r <= 0 means every Table 3.1 line is met; r > 0 is the least common relaxation of the lines
that the coupled margins leave attainable (the trade-off, reported per line).

Each controller has the fixed modal structure (:class:`ModalController`)

    K(s) = d + c_I / s + sum_b (c_b0 + c_b1 s) / (s^2 + a_b1 s + a_b0),  a_b0, a_b1 > 0,

started from the per-joint LMI design written in it exactly (plus blocks of extra poles
with zero residue, the freedom to roll off), so the optimisation starts where chapter 3
ends.  It is non-smooth (the least damped mode changes); SLSQP on the sorted least damped
modes of every model, with analytic eigenvalue derivatives (left and right eigenvectors)
and finite differences through the Tustin map and the Table 3.1 figures, is what
``hinfstruct``-style tools do in spirit.  The result is verified by the caller on the
validator's own period map (:func:`~cdhr_design.validation.stability.inner_gain_margin`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg
from scipy.optimize import minimize
from scipy.signal import cont2discrete

from ..errors import InputError
from ..results import Check, Result, Status
from .export import state_space_json
from .requirements import Requirements
from .verification import TABLE_3_1_LINES, Verification, verify

__all__ = ["ArmDesign", "ArmProblem", "ModalController", "ModelMargin", "least_damping",
           "optimise_arm", "requirement_table"]

#: eigenvalues per model constrained: the least damped oscillatory pairs, the largest real
N_PAIRS, N_REAL = 4, 2
#: Table 3.1 lines in the order of :func:`~.verification.verify`
LINES = TABLE_3_1_LINES


@dataclass(frozen=True)
class ModalController:
    """K(s) = d + c_I / s + sum_b (c_b0 + c_b1 s) / (s^2 + a_b1 s + a_b0): an integrator
    and ``n_blocks`` second-order blocks (real or complex pole pairs, always stable).

    Parameter vector theta: [ln a_b0, ln a_b1 for each block], c_I, [c_b0, c_b1 for each
    block], d.  Units: the controller maps force error [N] to command [per mille].
    """

    n_blocks: int

    @property
    def order(self) -> int:
        """Number of states."""
        return 1 + 2 * self.n_blocks

    @property
    def size(self) -> int:
        """Number of parameters."""
        return 2 + 4 * self.n_blocks

    def statespace(self, theta) -> tuple[np.ndarray, ...]:
        """Continuous (A, B, C, D)."""
        nb = self.n_blocks
        th = np.asarray(theta, float)
        a = np.zeros((self.order, self.order))
        b = np.zeros((self.order, 1))
        c = np.zeros((1, self.order))
        b[0, 0] = 1.0
        c[0, 0] = th[2 * nb]
        for k in range(nb):
            i = 1 + 2 * k
            a[i, i + 1] = 1.0
            a[i + 1, i] = -np.exp(th[2 * k])
            a[i + 1, i + 1] = -np.exp(th[2 * k + 1])
            b[i + 1, 0] = 1.0
            c[0, i] = th[2 * nb + 1 + 2 * k]
            c[0, i + 1] = th[2 * nb + 2 + 2 * k]
        return a, b, c, np.array([[th[-1]]])

    def continuous(self, theta) -> control.StateSpace:
        """The controller as a python-control system."""
        return control.ss(*self.statespace(theta))

    def discrete(self, theta, dt: float) -> tuple[np.ndarray, ...]:
        """Tustin discretisation (A, B, C, D) at sample time ``dt`` [s] (as
        :func:`~.export.discretise`)."""
        ad, bd, cd, dd, _ = cont2discrete(self.statespace(theta), dt, method="bilinear")
        return ad, bd, cd, dd

    def fit(self, controller, extra=()) -> np.ndarray:
        """theta of ``controller`` (a continuous SISO system with one pole at the origin
        and otherwise stable distinct poles) written exactly in this structure; the blocks
        it does not need get poles taken in turn from ``extra`` [rad/s, positive rates]
        with zero residue."""
        k = control.ss(controller)
        a, b, c, d = (np.atleast_2d(np.asarray(m, float)) for m in (k.A, k.B, k.C, k.D))
        lam, vec = np.linalg.eig(a)
        res = (c @ vec).ravel() * np.linalg.solve(vec, b).ravel()
        integ = np.abs(lam) < 1e-9 * max(1.0, np.abs(lam).max())
        if integ.sum() != 1:
            raise InputError(f"modal fit: expected one integrator, the controller has "
                             f"{int(integ.sum())} poles at the origin")
        c_i = float(np.real(res[integ][0]))
        blocks = []
        rest = [(p, r) for p, r, z in zip(lam, res, integ, strict=True) if not z]
        if any(p.real >= 0 for p, _ in rest):
            raise InputError("modal fit: the controller has an unstable pole")
        cplx = [(p, r) for p, r in rest if p.imag > 1e-9 * abs(p)]
        real = sorted([(p.real, r.real) for p, r in rest if abs(p.imag) <= 1e-9 * abs(p)])
        for p, r in cplx:
            blocks.append((abs(p) ** 2, -2 * p.real, -2 * (r * np.conj(p)).real, 2 * r.real))
        extra = iter(extra)
        pool = list(real)
        while len(blocks) < self.n_blocks:
            while len(pool) < 2:
                try:
                    pool.append((-float(next(extra)), 0.0))
                except StopIteration:
                    raise InputError(f"modal fit: {self.n_blocks} blocks, not enough extra "
                                     "poles to fill them") from None
            (p1, r1), (p2, r2) = pool.pop(0), pool.pop(0)
            blocks.append((p1 * p2, -(p1 + p2), -(r1 * p2 + r2 * p1), r1 + r2))
        if pool:
            raise InputError(f"modal fit: the controller has {len(cplx)} complex pairs and "
                             f"{len(real)} real poles besides the integrator; "
                             f"{self.n_blocks} blocks cannot hold them")
        th = np.zeros(self.size)
        nb = self.n_blocks
        for k, (a0, a1, c0, c1) in enumerate(blocks):
            th[2 * k], th[2 * k + 1] = np.log(a0), np.log(a1)
            th[2 * nb + 1 + 2 * k], th[2 * nb + 2 + 2 * k] = c0, c1
        th[2 * nb] = c_i
        th[-1] = float(d[0, 0])
        return th


def _damping(lam: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(zeta, s) of discrete eigenvalues: s = ln(lambda) / T, zeta = -Re s / |s|."""
    lam = lam.astype(complex)
    lam = np.where(np.abs(lam) < 1e-12, 1e-12, lam)     # a dead-beat mode: s -> -inf
    s = np.log(lam) / dt
    mag = np.abs(s)
    return np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 1.0), s


def least_damping(matrix: np.ndarray, dt: float) -> float:
    """The least damping ratio of the oscillatory modes of a discrete closed-loop matrix
    (s = ln(lambda) / T), or -1 if a real eigenvalue lies outside the unit circle [-]."""
    lam = np.linalg.eigvals(matrix)
    zeta, _ = _damping(lam, dt)
    osc = np.abs(lam.imag) > 1e-9
    worst = float(zeta[osc].min()) if osc.any() else 1.0
    real = lam[~osc].real
    if real.size and np.max(np.abs(real)) > 1.0 + 1e-9:
        return -1.0
    return worst


@dataclass(frozen=True)
class ModelMargin:
    """The coupled closed loop of one design model.

    Attributes
    ----------
    label : which model (plant, tau_d, pose index)
    damping : least damping ratio of the oscillatory modes at the design gains [-]
    damping_scaled : the same with the inner gains times the margin scale [-]
    frequency_hz : frequency of the least damped mode at the design gains [Hz]
    """

    label: str
    damping: float
    damping_scaled: float
    frequency_hz: float


@dataclass(frozen=True, eq=False)
class ArmDesign(Result):
    """Result of :func:`optimise_arm`.

    Attributes
    ----------
    structure : the controllers' :class:`ModalController`
    theta : (n, size) parameters per joint
    controllers : the continuous controllers (python-control), joint order
    discrete : the Tustin-discretised (A, B, C, D) per joint
    verification : per joint, Table 3.1 on its held-joint plant
    margins : per design model, the coupled closed loop's least damping
    relaxation : the least common relaxation r of the Table 3.1 lines (<= 0: all met)
    damping_required, scale_margin : the coupled targets used
    status : ``Status.PASSED`` when ``outcome`` is "met", else ``Status.FAILED``
    outcome : "met", "relaxed" (the coupled targets hold, Table 3.1 relaxed by r) or
        "not met" (the coupled targets do not hold: see ``detail``)
    detail : the optimiser's message and counts
    iterations : optimiser iterations
    time_s : wall time [s]
    """

    structure: ModalController
    theta: np.ndarray
    controllers: tuple[control.StateSpace, ...]
    discrete: tuple[tuple[np.ndarray, ...], ...]
    verification: tuple[Verification, ...]
    margins: tuple[ModelMargin, ...]
    relaxation: float
    damping_required: float
    scale_margin: float
    status: Status
    outcome: str
    detail: str
    iterations: int
    time_s: float

    @property
    def least_damping(self) -> float:
        """The least damping over every model at the design gains [-]."""
        return min(m.damping for m in self.margins)

    @property
    def passed(self) -> bool:
        """The coupled targets hold at every model and every Table 3.1 line is met."""
        return self.outcome == "met"

    def table(self) -> str:
        """Table 3.1 per joint (joints numbered 1..n), the least damping per model and the
        optimiser's account."""
        rows = ["Table 3.1 per joint on its held-joint plant (! = not met):",
                requirement_table(self, range(1, len(self.controllers) + 1)), "",
                f"{'model':28s} {'least damping':>13s} {'scaled':>8s} {'f [Hz]':>8s}"]
        rows += [f"{m.label:28s} {m.damping:13.4f} {m.damping_scaled:8.4f} "
                 f"{m.frequency_hz:8.3g}" for m in self.margins]
        rows += ["", f"least damping {self.least_damping:.4f} (required "
                 f"{self.damping_required:g}, and >= 0 with the gains x {self.scale_margin:g});"
                 f" Table 3.1 relaxation {self.relaxation:+.4g}",
                 f"{self.outcome} ({self.status}); optimiser: {self.detail}; "
                 f"{self.time_s:.1f} s"]
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """JSON-ready: the controllers (continuous and Tustin-discretised ``{A, B, C, D}``,
        error [N] -> command [per mille]), Table 3.1 per joint, the margins per model, the
        relaxation, the targets, ``status``, ``outcome``, ``detail``, ``iterations``,
        ``time_s``."""
        return {
            "n_blocks": self.structure.n_blocks,
            "theta": np.asarray(self.theta, float).tolist(),
            "controllers": [state_space_json(k) for k in self.controllers],
            "discrete": [{k: np.atleast_2d(m).tolist() for k, m in zip("ABCD", d,
                                                                        strict=True)}
                         for d in self.discrete],
            "verification": [{"stable": v.stable, "table_3_1": v.to_dict()}
                             for v in self.verification],
            "margins": [{"model": m.label, "least_damping": m.damping,
                         "least_damping_scaled": m.damping_scaled,
                         "frequency_Hz": m.frequency_hz} for m in self.margins],
            "relaxation": self.relaxation, "damping_required": self.damping_required,
            "scale_margin": self.scale_margin, "status": Status(self.status).value,
            "outcome": self.outcome, "detail": self.detail, "iterations": self.iterations,
            "time_s": self.time_s}


def _eig_pairs(m: np.ndarray, dt: float, vectors: bool = True, lam=None):
    """Eigenvalues of a discrete closed-loop matrix and the constrained ones: the N_PAIRS
    least damped oscillatory ones (Im > 0) and the N_REAL largest real ones; with
    ``vectors`` also their right and left eigenvectors (columns of ``vr``, ``wl``: ``m v =
    lambda v``, ``w^H m = lambda w^H``, one column per constrained eigenvalue, in the
    order osc then real), by inverse iteration on ``m - lambda I`` (one LU per
    eigenvalue: a fraction of a full decomposition with vectors, whose cost is in the
    vectors of the modes no constraint reads).  ``lam``: the eigenvalues of ``m`` if
    already computed."""
    if lam is None:
        lam = linalg.eigvals(m, check_finite=False)
    zeta, s = _damping(lam, dt)
    osc = np.flatnonzero(lam.imag > 1e-9)
    osc = osc[np.argsort(zeta[osc])][:N_PAIRS]
    real = np.flatnonzero(np.abs(lam.imag) <= 1e-9)
    real = real[np.argsort(-np.abs(lam[real].real))][:N_REAL]
    if not vectors:
        return lam, None, None, zeta, s, osc, real
    picked = np.concatenate([osc, real])
    vr = np.empty((m.shape[0], picked.size), complex)
    wl = np.empty_like(vr)
    eye = np.eye(m.shape[0])
    for j, idx in enumerate(picked):
        vr[:, j], wl[:, j] = _eigenvectors(m, lam[idx], eye)
    return lam, wl, vr, zeta, s, osc, real


def _eigenvectors(m: np.ndarray, lam: complex, eye: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Right and left unit eigenvectors of ``m`` for its (simple) eigenvalue ``lam``: two
    steps of inverse iteration with ``m - lam I`` shifted by a relative 1e-10 (so that the
    factor is not exactly singular)."""
    shift = lam + 1e-10 * max(abs(lam), 1.0)
    # LAPACK's zgetrf/zgetrs directly: what lu_factor and lu_solve call, without their
    # argument handling (half the time of these small solves, measured)
    lu, piv, info = _ZGETRF(m - shift * eye)
    if info < 0:
        raise ValueError(f"zgetrf: illegal argument {-info}")
    n = m.shape[0]
    out = []
    for trans in (0, 2):                 # (m - lam I) v = b; (m - lam I)^H w = b
        x = np.full(n, 1.0 / np.sqrt(n), complex)
        for _ in range(2):
            x, info = _ZGETRS(lu, piv, x, trans=trans)
            x /= np.linalg.norm(x)
        out.append(x)
    return out[0], out[1]


_ZGETRF, _ZGETRS = linalg.lapack.get_lapack_funcs(("getrf", "getrs"), dtype=np.complex128)


class ArmProblem:
    """The constraints of :func:`optimise_arm` and their derivatives, for SLSQP.

    Parameters
    ----------
    structure : ModalController
        The controllers' structure.
    theta0 : array_like, shape (n, structure.size)
        Start parameters per joint; the optimiser's variable ``x`` is the scaled offset
        from them plus the relaxation r (last entry).
    models : sequence
        Coupled models (``open_loop()``, ``closed_loop(inner)``, ``dt``).
    plants : sequence
        Per joint the held-joint loop on which Table 3.1 is checked.
    req : Requirements
    damping_min : float
        Least damping ratio required of every model, -.
    scale_margin : float
        Inner-gain scale that must still be stable, -.
    dt : float
        Controller sample time, s.
    points : int
        Step-response samples of the Table 3.1 figures.
    """

    def __init__(self, structure, theta0, models, plants, req, damping_min, scale_margin,
                 dt, points):
        self.st = structure
        self.theta0 = np.asarray(theta0, float)
        self.n = self.theta0.shape[0]
        self.models = list(models)
        self.plants = list(plants)
        self.req = req
        self.zmin, self.kscale = damping_min, scale_margin
        self.dt = dt
        self.points = points
        self.blocks = [m.open_loop() for m in self.models]
        self.width = np.maximum(np.abs(self.theta0), 1e-3)
        self.width[:, :2 * structure.n_blocks] = 1.0          # log-poles: absolute
        self._cache = {}
        #: the closed-loop eigenvalues at the last x (SLSQP asks for the constraints and
        #: then their Jacobian at the same x: the Jacobian reuses them)
        self._eigs: tuple[bytes, list] = (b"", [])

    def theta(self, x):
        """Controller parameters per joint at the optimiser's variable ``x``."""
        return self.theta0 + self.width * x[:-1].reshape(self.theta0.shape)

    # -- coupled constraints --------------------------------------------------------
    def discretised(self, th):
        """Tustin (A, B, C, D) per joint at the parameters ``th``."""
        return [self.st.discrete(t, self.dt) for t in th]

    def _disc_jac(self, th):
        """d vec(Ad, Bd, Cd, Dd) / d theta per joint (forward differences)."""
        out = []
        for i, t in enumerate(th):
            base = np.concatenate([np.ravel(m) for m in self.st.discrete(t, self.dt)])
            jac = np.zeros((base.size, t.size))
            for k in range(t.size):
                h = 1e-6 * self.width[i, k]
                tp = t.copy()
                tp[k] += h
                jac[:, k] = (np.concatenate([np.ravel(m) for m in
                                             self.st.discrete(tp, self.dt)]) - base) / h
            out.append(jac)
        return out

    def _memo(self, fn, x, grad: bool):
        """SLSQP asks for a constraint's values and its Jacobian at the same x apart."""
        key = (fn.__name__, x.tobytes(), grad)
        if key not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = fn(x, grad)
        return self._cache[key]

    def coupled(self, x, grad: bool):
        return self._memo(self._coupled, x, grad)

    def _coupled(self, x, grad: bool):
        th = self.theta(x)
        disc = self.discretised(th)
        djac = self._disc_jac(th) if grad else None
        o = self.st.order
        vals, grads = [], []
        here = x.tobytes()
        known = self._eigs[1] if self._eigs[0] == here else None
        eigs = []
        for (phi, gamma, h), model in zip(self.blocks, self.models, strict=True):
            for k, target in ((1.0, self.zmin), (self.kscale, 0.0)):
                inner = [(a, b, k * c, k * d) for a, b, c, d in disc]
                mat = model.closed_loop(inner)
                lam, wl, vr, zeta, s, osc, real = _eig_pairs(
                    mat, self.dt, vectors=grad,
                    lam=None if known is None else known[len(eigs)])
                eigs.append(lam)
                ns = phi.shape[0]
                osc_set = set(int(i) for i in osc)
                for col, idx in enumerate([int(i) for i in osc] + [int(i) for i in real]):
                    if idx in osc_set:
                        vals.append(zeta[idx] - target)
                    else:
                        vals.append(-np.log(abs(lam[idx].real)) / self.dt * 1e-2)
                    if not grad:
                        continue
                    v, w = vr[:, col], wl[:, col]
                    den = np.conj(w) @ v
                    vs, vx = v[:ns], v[ns:].reshape(self.n, o)
                    ws, wx = w[:ns], w[ns:].reshape(self.n, o)
                    ev = h @ vs                                   # force errors in the mode
                    a_i = np.conj(ws) @ gamma                     # per joint
                    g = np.zeros(self.theta0.shape)
                    for i in range(self.n):
                        d_a = np.outer(np.conj(wx[i]), vx[i])     # d lambda / d Ad
                        d_b = np.conj(wx[i]) * ev[i]              # / d Bd
                        d_c = k * a_i[i] * vx[i]                  # / d Cd
                        d_d = k * a_i[i] * ev[i]                  # / d Dd
                        dl = np.concatenate([d_a.ravel(), d_b, d_c, [d_d]]) / den
                        dlam = dl @ djac[i]
                        if idx in osc_set:
                            sv = s[idx]
                            ds = dlam / (lam[idx] * self.dt)
                            mag3 = abs(sv) ** 3
                            g[i] = (-sv.imag ** 2 / mag3) * ds.real + \
                                (sv.real * sv.imag / mag3) * ds.imag
                        else:
                            g[i] = -np.real(dlam / lam[idx]) / self.dt * 1e-2
                    grads.append(np.append((g * self.width).ravel(), 0.0))
                while len(vals) % (N_PAIRS + N_REAL):       # fewer modes than slots
                    vals.append(1.0)
                    if grad:
                        grads.append(np.zeros(x.size))
        self._eigs = (here, eigs)
        return np.array(vals), (np.array(grads) if grad else None)

    # -- Table 3.1 constraints --------------------------------------------------------
    def ratios_joint(self, i, t):
        k = self.st.continuous(t)
        v = verify(k, self.plants[i], self.req, points=self.points)
        if not v.stable:
            return np.full(len(LINES), 10.0)
        return np.array([min(c.achieved / c.required, 10.0) if np.isfinite(c.achieved)
                         else 10.0 for c in v.checks])

    def requirements(self, x, grad: bool):
        return self._memo(self._requirements, x, grad)

    def _requirements(self, x, grad: bool):
        th = self.theta(x)
        r = x[-1]
        vals, grads = [], []
        for i in range(self.n):
            base = self.ratios_joint(i, th[i])
            vals.append(1.0 + r - base)
            if grad:
                jac = np.zeros((len(LINES), x.size))
                for k in range(th.shape[1]):
                    h = 1e-4
                    tp = th[i].copy()
                    tp[k] += h * self.width[i, k]
                    jac[:, i * th.shape[1] + k] = -(self.ratios_joint(i, tp) - base) / h
                jac[:, -1] = 1.0
                grads.append(jac)
        v = np.concatenate(vals)
        return v, (np.vstack(grads) if grad else None)


def _margins(problem: ArmProblem, x, labels) -> tuple[ModelMargin, ...]:
    th = problem.theta(x)
    disc = problem.discretised(th)
    out = []
    for model, label in zip(problem.models, labels, strict=True):
        mats = [model.closed_loop([(a, b, k * c, k * d) for a, b, c, d in disc])
                for k in (1.0, problem.kscale)]
        lam = np.linalg.eigvals(mats[0])
        zeta, s = _damping(lam, problem.dt)
        osc = np.abs(lam.imag) > 1e-9
        f = float(abs(s[osc][np.argmin(zeta[osc])].imag) / (2 * np.pi)) if osc.any() else 0.0
        out.append(ModelMargin(label, least_damping(mats[0], problem.dt),
                               least_damping(mats[1], problem.dt), f))
    return tuple(out)


def optimise_arm(initial, plants, models, *, requirements: Requirements | None = None,
                 damping_min: float = 0.012, scale_margin: float = 1.6, rate: float = 200.0,
                 extra_blocks: int = 1, extra_pole: float = 300.0, max_iter: int = 60,
                 points: int = 4001, slack: float = 0.1,
                 labels=None, progress=None) -> ArmDesign:
    """Tune the decentralised inner controllers on the coupled models (module docstring).

    Parameters
    ----------
    initial : per joint, the continuous starting controller (the per-joint design's
        reduced controller: error [N] -> command [per mille], one integrator)
    plants : per joint, the held-joint loop G_p G_a (command [per mille] -> dF [N]) on
        which Table 3.1 is checked
    models : the coupled models, each with ``open_loop()``, ``closed_loop(inner)`` and
        ``dt`` (:class:`~cdhr_design.validation.coupled.CoupledModel`)
    requirements : Table 3.1 (default)
    damping_min : least damping ratio required of every model's closed loop [-]
    scale_margin : the inner gains times this must still be stable on every model [-]
    rate : controller rate [Hz] (Tustin discretisation)
    extra_blocks : second-order blocks added to the largest per-joint structure, with
        zero residue at the start: the freedom to roll off
    extra_pole : the first added pole [rad/s]; further ones double
    max_iter : SLSQP iterations
    slack : the Table 3.1 slack [-] (fraction of each requirement) beyond which the
        optimiser stops improving the lines
    points : samples of the step response in the Table 3.1 figures while optimising
        (the final verification uses :func:`~.inner.verify`'s default)
    labels : per model, a label for the margins table
    progress : optional ``progress(iteration, max_iter, relaxation, least_damping)``

    Returns
    -------
    ArmDesign
    """
    t0 = time.perf_counter()
    req = requirements or Requirements()
    models = list(models)
    if not models:
        raise InputError("optimise_arm: no coupled models given")
    n = len(initial)
    if len(plants) != n or models[0].n != n:
        raise InputError(f"optimise_arm: {n} controllers, {len(plants)} plants, models of "
                         f"{models[0].n} joints")
    if extra_blocks < 0:
        raise InputError("optimise_arm: extra_blocks must be >= 0")

    def blocks_needed(k):
        lam = np.linalg.eigvals(np.atleast_2d(control.ss(k).A))
        lam = lam[np.abs(lam) > 1e-9 * max(1.0, float(np.abs(lam).max(initial=0.0)))]
        n_cplx = int(np.sum(lam.imag > 1e-9 * np.abs(lam)))
        n_real = int(np.sum(np.abs(lam.imag) <= 1e-9 * np.abs(lam)))
        return n_cplx + -(-n_real // 2)

    n_blocks = max(blocks_needed(k) for k in initial) + extra_blocks
    st = ModalController(n_blocks)
    first = float(extra_pole)
    theta0 = [st.fit(k, (first * 2.0 ** j for j in range(4 * n_blocks))) for k in initial]
    theta0 = np.array(theta0)
    dt = 1.0 / rate
    labels = list(labels) if labels is not None else [f"model {k}" for k in range(len(models))]
    plants = [control.ss(p) for p in plants]             # converted once, verified often
    prob = ArmProblem(st, theta0, models, plants, req, damping_min, scale_margin, dt, points)
    x0 = np.zeros(theta0.size + 1)
    cons = [{"type": "ineq", "fun": lambda x: prob.coupled(x, False)[0],
             "jac": lambda x: prob.coupled(x, True)[1]},
            {"type": "ineq", "fun": lambda x: prob.requirements(x, False)[0],
             "jac": lambda x: prob.requirements(x, True)[1]}]
    r0 = float(np.max(-prob.requirements(x0, False)[0]))
    x0[-1] = max(r0, 0.0)
    count = [0]
    best = [None, np.inf]          # the feasible iterate with the least relaxation

    def callback(x):
        count[0] += 1
        zeta = prob.coupled(x, False)[0]
        worst = min(float(zeta.min()), float(prob.requirements(x, False)[0].min()))
        if worst >= -1e-6 and x[-1] < best[1]:
            best[0], best[1] = x.copy(), float(x[-1])
        if progress is not None:
            progress(count[0], max_iter, float(x[-1]), float(zeta.min() + damping_min))

    # r is floored at -slack: once every Table 3.1 line has that slack the coupled targets
    # are what matters, and the optimiser stops instead of trading them for more slack
    bounds = [(-3.0, 3.0)] * theta0.size + [(-float(slack), 20.0)]
    res = minimize(lambda x: x[-1], x0, jac=lambda x: np.eye(x.size)[-1], method="SLSQP",
                   bounds=bounds, constraints=cons, callback=callback,
                   options={"maxiter": max_iter, "ftol": 1e-6})
    x = res.x if best[0] is None else best[0]
    th = prob.theta(x)
    conts = tuple(st.continuous(t) for t in th)
    discs = tuple(st.discrete(t, dt) for t in th)
    ver = tuple(verify(k, p, req) for k, p in zip(conts, plants, strict=True))
    margins = _margins(prob, x, labels)
    coupled_ok = all(m.damping >= damping_min - 1e-9 and m.damping_scaled >= 0
                     for m in margins)
    table_ok = all(v.passed for v in ver)
    relax = max(max((c.achieved / c.required - 1.0) for c in v.checks) if v.stable
                else float("inf") for v in ver)
    outcome = "met" if coupled_ok and table_ok else ("relaxed" if coupled_ok else "not met")
    detail = (f"SLSQP: {res.message} ({res.nit} iterations, {res.nfev} evaluations); "
              f"{len(models)} models x 2 gain scales, {N_PAIRS} least damped pairs and "
              f"{N_REAL} real eigenvalues each")
    return ArmDesign(structure=st, theta=th, controllers=conts, discrete=discs,
                     verification=ver, margins=margins, relaxation=float(relax),
                     damping_required=damping_min, scale_margin=scale_margin,
                     status=Status.PASSED if outcome == "met" else Status.FAILED,
                     outcome=outcome, detail=detail, iterations=int(res.nit),
                     time_s=time.perf_counter() - t0)


def requirement_table(design: ArmDesign, joints) -> str:
    """Per joint, each Table 3.1 line required and achieved on its held-joint plant."""
    rows = [f"{'line':14s} {'required':>9s} " + " ".join(f"{f'J{j}':>9s}" for j in joints)]
    for k, name in enumerate(LINES):
        req = design.verification[0].checks[k].required if design.verification[0].stable \
            else float("nan")
        vals = []
        for v in design.verification:
            if not v.stable:
                vals.append(f"{'unstable':>9s}")
                continue
            c: Check = v.checks[k]
            vals.append(f"{c.achieved:9.4g}" + ("" if c.passed else "!"))
        unit = design.verification[0].checks[k].unit if design.verification[0].stable else ""
        rows.append(f"{name + ' [' + unit + ']':14s} {req:9.4g} " + " ".join(vals))
    return "\n".join(rows)
