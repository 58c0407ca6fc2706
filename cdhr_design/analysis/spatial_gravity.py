"""Gravity torque of a spatial robot's joints over its workspace: how much of each joint's
gravity torque its own angle explains, and what a fixed gravity-compensating pulley
(chapter 4) leaves over the configurations (the configuration-dependent case of 6.2).

A pulley pair on joint i produces a torque that is a function of q_i alone (eq. (4.36),
the profile is fixed in the frame of the preceding link).  The best such function in the
least-squares sense over a sample of configurations is the conditional mean of the
gravity torque tau_g,i given q_i; it is estimated here by a truncated Fourier series in
q_i (the chain's gravity torque is a trigonometric polynomial in each angle; with the
gear joints of eq. (5.5) each q_i turns two axes, so its harmonics reach 2 and more once
products with the other joints are averaged).  Its residual is what *no* fixed pulley on
joint i can remove.  The same fit against q_j (j != i) gives the share of the variance
of tau_g,i that q_j explains alone (a first-order sensitivity index; with K samples and
2 H + 1 coefficients an unrelated joint still shows about 2 H / K by chance).

The pulley itself is designed by :func:`~cdhr_design.pulley.design_for_robot` at one pose
(the other joints held there) and its verified net torque is subtracted from the gravity
torque at every sampled configuration: the torque the motor still carries.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..models.robots import chain_of
from ..params import Robot, load_robot
from ..results import Result, Status

__all__ = ["DOMINANT_SHARE", "HARMONICS", "LIMIT_RAD", "GravityDependence",
           "PulleyCompensation", "fourier_basis", "gravity_dependence",
           "pulley_compensation"]

#: Fourier harmonics of the one-joint fit [-]
HARMONICS = 4
#: share of var(tau_g,i) q_i must explain alone for joint i to count as "one joint
#: dominates" (a pulley on it is worth designing) [-]
DOMINANT_SHARE = 0.5
#: ASSUMED joint limits |q_i| <= 60 deg of the spatial concept (the spec gives none; with
#: the gear joints each module then bends by up to 120 deg) [rad]
LIMIT_RAD = np.pi / 3
#: gradient share (:attr:`GravityDependence.gradient_share`) from which a joint is named as
#: one tau_g,i depends on [-]
NAMED_SHARE = 0.1


def fourier_basis(theta, harmonics: int = HARMONICS) -> np.ndarray:
    """Columns 1, cos(k theta), sin(k theta) for k = 1..``harmonics`` of angles ``theta``
    [rad]; shape (len(theta), 2 harmonics + 1)."""
    th = np.atleast_1d(np.asarray(theta, float))
    cols = [np.ones_like(th)]
    for k in range(1, int(harmonics) + 1):
        cols += [np.cos(k * th), np.sin(k * th)]
    return np.column_stack(cols)


def _fit(theta: np.ndarray, values: np.ndarray, harmonics: int) -> np.ndarray:
    coef, *_ = np.linalg.lstsq(fourier_basis(theta, harmonics), values, rcond=None)
    return coef


@dataclass(frozen=True, eq=False)
class GravityDependence(Result):
    """Gravity torques over sampled configurations and their one-joint fits.

    Attributes
    ----------
    robot : parameter-set name
    q_min, q_max : (n,) joint limits sampled [rad]
    q : (K, n) sampled configurations (uniform within the limits) [rad]
    tau : (K, n) gravity torque g(q) = dU/dq of the chain at each [N m] (eq. (2.35)'s
        gravity term; for a gear joint the generalised torque of q_i, both axes)
    harmonics : Fourier harmonics of the fits [-]
    coefficients : (n, 2 H + 1) fit of tau_g,i on q_i alone (:func:`fourier_basis`) [N m]
    share : (n, n) share of var(tau_g,i) explained by q_j alone (row i, column j) [-]
    gradient_share : (n, n) E[(d tau_g,i / d q_j)^2] var(q_j), normalised over j (row i):
        how much of tau_g,i's variation each joint drives, also through products with
        the other joints that no one-joint fit sees (a derivative-based sensitivity) [-]
    threshold : :data:`DOMINANT_SHARE` used for :attr:`dominant` [-]
    seed : random seed of the sample
    """

    robot: str
    q_min: np.ndarray
    q_max: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    harmonics: int
    coefficients: np.ndarray
    share: np.ndarray
    gradient_share: np.ndarray
    threshold: float = DOMINANT_SHARE
    seed: int = 0

    @property
    def status(self) -> Status:
        """``SOLVED``: an analysis, no requirement attached."""
        return Status.SOLVED

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    def fit(self, i: int, theta) -> np.ndarray:
        """The best function of q_i alone for tau_g,i (0-based joint ``i``) at angles
        ``theta`` [rad] -> [N m]."""
        return fourier_basis(theta, self.harmonics) @ self.coefficients[i]

    @property
    def residual(self) -> np.ndarray:
        """(K, n) tau_g,i minus its one-joint fit at the samples [N m]: what no fixed
        pulley on joint i removes."""
        return np.column_stack([self.tau[:, i] - self.fit(i, self.q[:, i])
                                for i in range(self.n)])

    @property
    def own_share(self) -> np.ndarray:
        """(n,) share of var(tau_g,i) explained by q_i alone [-]."""
        return np.diag(self.share).copy()

    @property
    def torque_range(self) -> np.ndarray:
        """(n,) max - min of tau_g,i over the samples [N m]."""
        return np.ptp(self.tau, axis=0)

    @property
    def residual_rms(self) -> np.ndarray:
        """(n,) RMS of :attr:`residual` [N m]."""
        return np.sqrt(np.mean(self.residual**2, axis=0))

    @property
    def residual_max(self) -> np.ndarray:
        """(n,) max |:attr:`residual`| [N m]."""
        return np.max(np.abs(self.residual), axis=0)

    @property
    def dominant(self) -> tuple[int, ...]:
        """0-based joints whose own angle explains at least :attr:`threshold` of their
        gravity torque's variance."""
        return tuple(int(i) for i in np.flatnonzero(self.own_share >= self.threshold))

    def depends_on(self, i: int) -> tuple[int, ...]:
        """0-based joints with a :attr:`gradient_share` of tau_g,i of at least
        :data:`NAMED_SHARE`, largest first."""
        row = self.gradient_share[i]
        return tuple(int(j) for j in np.argsort(-row) if row[j] >= NAMED_SHARE)

    def table(self) -> str:
        """One line per joint: range, own share, fit residual (RMS, max, of the range),
        the joints the torque depends on (gradient shares)."""
        rows = [f"gravity torque over {len(self.q)} configurations within "
                f"[{np.degrees(self.q_min.min()):.0f}, {np.degrees(self.q_max.max()):.0f}]"
                " deg (uniform)",
                f"{'joint':6s} {'range [N m]':>12s} {'own share':>10s} {'res RMS [N m]':>14s} "
                f"{'res max [N m]':>14s} {'RMS/range':>10s} {'max/range':>10s}  depends on "
                "(gradient share)"]
        rng = self.torque_range
        for i in range(self.n):
            dep = ", ".join(f"J{j + 1} {100 * self.gradient_share[i, j]:.0f} %"
                            for j in self.depends_on(i))
            rows.append(f"J{i + 1:<5d} {rng[i]:12.4g} {100 * self.own_share[i]:9.1f}% "
                        f"{self.residual_rms[i]:14.4g} {self.residual_max[i]:14.4g} "
                        f"{100 * self.residual_rms[i] / rng[i]:9.1f}% "
                        f"{100 * self.residual_max[i] / rng[i]:9.1f}%  {dep}")
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """Per joint: torque range [N m], own share [-], fit residual RMS and max [N m],
        the share matrix [-], the dominant joints (1-based)."""
        return {"robot": self.robot, "samples": int(len(self.q)),
                "q_min_rad": self.q_min.tolist(), "q_max_rad": self.q_max.tolist(),
                "harmonics": self.harmonics, "torque_range_Nm": self.torque_range.tolist(),
                "own_share": self.own_share.tolist(), "share": self.share.tolist(),
                "gradient_share": self.gradient_share.tolist(),
                "residual_rms_Nm": self.residual_rms.tolist(),
                "residual_max_Nm": self.residual_max.tolist(),
                "dominant_joints": [i + 1 for i in self.dominant]}

    def plot(self, path=None, **kw):
        """tau_g,i against q_i with the one-joint fit, per joint
        (:func:`~cdhr_design.plotting.spatial.plot_gravity_dependence`)."""
        from ..plotting.spatial import plot_gravity_dependence

        return plot_gravity_dependence(self, path, **kw)


def _limits(robot: Robot, q_min, q_max) -> tuple[np.ndarray, np.ndarray]:
    n = robot.n_joints
    lo = np.full(n, -LIMIT_RAD) if q_min is None else np.broadcast_to(
        np.asarray(q_min, float), (n,)).copy()
    hi = np.full(n, LIMIT_RAD) if q_max is None else np.broadcast_to(
        np.asarray(q_max, float), (n,)).copy()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise InputError(f"{robot.name}: joint limits must be finite with q_max > q_min "
                         f"[rad], got {lo.tolist()} .. {hi.tolist()}")
    return lo, hi


def gravity_dependence(robot: Robot | str = "spatial5_concept", *, q_min=None, q_max=None,
                       samples: int = 2000, harmonics: int = HARMONICS, seed: int = 0,
                       threshold: float = DOMINANT_SHARE) -> GravityDependence:
    """Sample the chain's gravity torque over the joint limits and fit each joint's on its
    own angle (module docstring).

    Parameters
    ----------
    robot : parameter set or built-in name
    q_min, q_max : joint limits [rad], scalars or (n,); default -+ :data:`LIMIT_RAD`
        (ASSUMED, the spec gives none)
    samples : number of configurations K (uniform, independent joints) [-]
    harmonics : Fourier harmonics H of the fits [-]
    seed : random seed
    threshold : own share from which a joint counts as dominated by its own angle [-]

    Returns
    -------
    GravityDependence

    Raises
    ------
    InputError
        Limits not finite or not increasing, fewer samples than 4 (2 H + 1) fit
        coefficients.

    Examples
    --------
    >>> dep = gravity_dependence("spatial5_concept", samples=400)
    >>> dep.tau.shape
    (400, 5)
    """
    robot = load_robot(robot) if isinstance(robot, str) else robot
    lo, hi = _limits(robot, q_min, q_max)
    harmonics = int(harmonics)
    if harmonics < 1 or int(samples) < 4 * (2 * harmonics + 1):
        raise InputError(f"gravity_dependence: need harmonics >= 1 and samples >= "
                         f"{4 * (2 * max(harmonics, 1) + 1)}, got {harmonics}, {samples}")
    chain = chain_of(robot)
    rng = np.random.default_rng(seed)
    q = lo + rng.random((int(samples), robot.n_joints)) * (hi - lo)
    tau = np.array([chain.gravity_torque(qk) for qk in q])
    n = robot.n_joints
    share = np.zeros((n, n))
    coef = np.zeros((n, 2 * harmonics + 1))
    for i in range(n):
        var = float(np.var(tau[:, i]))
        for j in range(n):
            c = _fit(q[:, j], tau[:, i], harmonics)
            res = tau[:, i] - fourier_basis(q[:, j], harmonics) @ c
            share[i, j] = 1.0 - float(np.var(res)) / var if var > 0 else 0.0
            if j == i:
                coef[i] = c
    h = 1e-6
    grad = np.zeros((len(q), n, n))                 # [k, i, j] = d tau_i / d q_j [N m/rad]
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        grad[:, :, j] = np.array([(chain.gravity_torque(qk + dq) - chain.gravity_torque(qk - dq))
                                  / (2 * h) for qk in q])
    nu = np.mean(grad**2, axis=0) * ((hi - lo) ** 2 / 12.0)[None, :]
    total = nu.sum(axis=1, keepdims=True)
    gshare = np.divide(nu, total, out=np.zeros_like(nu), where=total > 0)
    return GravityDependence(robot=robot.name, q_min=lo, q_max=hi, q=q, tau=tau,
                             harmonics=harmonics, coefficients=coef, share=share,
                             gradient_share=gshare,
                             threshold=float(threshold), seed=int(seed))


@dataclass(frozen=True, eq=False)
class PulleyCompensation(Result):
    """A gravity-compensating pulley pair on one joint, designed at one pose, and the
    torque it leaves over the sampled configurations.

    Attributes
    ----------
    joint : joint number (1-based)
    pose : (n,) the pose the pulley was designed at (other joints held there) [rad]
    report : the chapter 4 design (:class:`~cdhr_design.pulley.PulleyDesignReport`)
    method : the design method used (``"refined"`` when feasible, else ``"convex"``)
    theta : angles of the verified torque table [rad]
    net : verified net pulley torque on the joint at ``theta`` [N m]
    q : (K,) the joint's angle at the sampled configurations [rad]
    tau : (K,) its gravity torque there [N m]
    residual : (K,) ``tau - net(q)``: what the motor still carries [N m]
    floor_rms : RMS residual of the best function of q_i (the one-joint fit) [N m]
    """

    joint: int
    pose: np.ndarray
    report: Any
    method: str
    theta: np.ndarray
    net: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    residual: np.ndarray
    floor_rms: float

    @property
    def status(self) -> Status:
        """``PASSED`` when the pulley design is feasible (its verification), else
        ``FAILED``."""
        return Status.PASSED if self.report[self.method].feasible else Status.FAILED

    def pulley_torque(self, q) -> np.ndarray:
        """The pulley pair's net torque at joint angles ``q`` [rad] -> [N m] (linear
        between the verified angles)."""
        return np.interp(np.asarray(q, float), self.theta, self.net)

    @property
    def design_error(self) -> float:
        """Max |g_J - net| at the design pose over the range [N m] (chapter 4's figure)."""
        return float(self.report[self.method].max_abs_error)

    @property
    def rms_without(self) -> float:
        """RMS gravity torque over the samples without the pulley [N m]."""
        return float(np.sqrt(np.mean(self.tau**2)))

    @property
    def rms(self) -> float:
        """RMS of :attr:`residual` [N m]."""
        return float(np.sqrt(np.mean(self.residual**2)))

    @property
    def max(self) -> float:
        """Max |:attr:`residual`| [N m]."""
        return float(np.max(np.abs(self.residual)))

    def table(self) -> str:
        """Design error, residual RMS and max against the torque without a pulley and the
        one-joint floor."""
        rng = float(np.ptp(self.tau))
        return (f"J{self.joint} pulley ({self.method}, designed at pose "
                f"[{', '.join(f'{v:.3f}' for v in self.pose)}] rad): max error at the "
                f"design pose {self.design_error:.3g} N m; over the configurations RMS "
                f"{self.rms_without:.3g} -> {self.rms:.3g} N m (best fixed pulley "
                f"{self.floor_rms:.3g} N m), max {np.max(np.abs(self.tau)):.3g} -> "
                f"{self.max:.3g} N m ({100 * self.max / rng:.1f} % of the {rng:.3g} N m "
                "range)")

    def to_dict(self) -> dict[str, Any]:
        """Joint, method, pose [rad], design error [N m], RMS/max torque without and with
        the pulley [N m], the one-joint floor [N m]."""
        return {"joint": self.joint, "method": self.method, "pose_rad": self.pose.tolist(),
                "feasible": self.passed, "design_error_Nm": self.design_error,
                "rms_without_Nm": self.rms_without, "rms_Nm": self.rms,
                "max_without_Nm": float(np.max(np.abs(self.tau))), "max_Nm": self.max,
                "floor_rms_Nm": self.floor_rms}

    def plot(self, path=None, **kw):
        """Gravity torque and pulley torque against q_J over the samples
        (:func:`~cdhr_design.plotting.spatial.plot_pulley_residual`)."""
        from ..plotting.spatial import plot_pulley_residual

        return plot_pulley_residual(self, path, **kw)


def pulley_compensation(robot: Robot | str, dependence: GravityDependence, joint: int,
                        pose, *, n_grid: int = 101,
                        methods=("convex", "refined")) -> PulleyCompensation:
    """Design the chapter 4 pulley pair of ``joint`` (1-based) for g_J over its sampled
    range with the other joints at ``pose`` [rad] and evaluate what it leaves at
    ``dependence``'s configurations.

    Parameters
    ----------
    robot : parameter set or built-in name (the one ``dependence`` sampled)
    dependence : the sampled gravity torques (:func:`gravity_dependence`)
    joint : joint number J (1-based)
    pose : (n,) angles of all joints [rad]
    n_grid : design grid of the convex program [-]
    methods : chapter 4 methods to run (``"refined"`` is used when feasible)

    Returns
    -------
    PulleyCompensation

    Raises
    ------
    InputError
        ``joint`` not a joint of the robot, or ``dependence`` of another robot.
    """
    from ..pulley import design_for_robot

    robot = load_robot(robot) if isinstance(robot, str) else robot
    if dependence.robot != robot.name:
        raise InputError(f"pulley_compensation: gravity samples of {dependence.robot}, "
                         f"robot {robot.name}")
    if not 1 <= int(joint) <= robot.n_joints:
        raise InputError(f"joint must be in 1..{robot.n_joints}, got {joint}")
    i = int(joint) - 1
    lo, hi = float(dependence.q_min[i]), float(dependence.q_max[i])
    rep = design_for_robot(robot, int(joint), pose, theta_range=(lo, hi), n_grid=n_grid,
                           methods=methods)
    method = "refined" if "refined" in methods and rep["refined"].feasible else methods[0]
    ver = rep[method].verification
    theta, net = np.asarray(ver.theta, float), np.asarray(ver.net, float)
    qi, tau = dependence.q[:, i], dependence.tau[:, i]
    return PulleyCompensation(joint=int(joint), pose=np.asarray(pose, float), report=rep,
                              method=method, theta=theta, net=net, q=qi, tau=tau,
                              residual=tau - np.interp(qi, theta, net),
                              floor_rms=float(dependence.residual_rms[i]))
