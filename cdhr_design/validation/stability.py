"""Modes of the sampled closed loop, linearised at a pose: is the cascade stable on the
whole robot, and which mode is not?

The inner force loops are designed joint by joint (chapter 3: each on its cable and
actuator with the link side fixed); on a long arm the joints' force loops act on one
coupled structure.  Here the period map of the validator's closed loop -- the plant over
one 5 ms sample (RODAS3 steps, :func:`~cdhr_design.simulation.rosenbrock.rosenbrock_step`),
the sensors, the outer law, the discrete inner controllers and the feed-forward: the same
CasADi expressions that :func:`~.validate.validate` integrates -- is linearised at the
static equilibrium of a pose,

    s_{k+1} = Phi s_k,   Phi = d period / d s at (x*, z*),

and its eigenvalues give the modes: |lambda| > 1 grows, by the factor |lambda| per sample.
Each eigenvalue is read as a continuous mode, s = ln(lambda) / T (frequency, damping
ratio), with the joints that move in it.

What is linearised: the hardware without quantisation (rounding has no derivative; the
velocity is still the encoders' backward difference) and without limits (the analysis is
about small motions), and the drive **sliding without friction**: at rest the Karnopp
friction sticks and locks the motors (then nothing can oscillate), in motion the Coulomb
torque is constant for a direction of motion and drops out of the linearisation; its
dependence on the cable tensions eq. (2.22) is left out.  So the modes are those of the robot
while it moves -- what a slow path sees pose by pose.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..models import robots
from ..params.schema import Robot
from ..results import Result, Status
from .cascade import CascadeController
from .design import CascadeDesign, ValidationError, joint_numbers
from .hardware import HardwareModel
from .validator import damping_time_of, rest_state

#: the sensors of the validator without rounding, noise, range or actuator limits
LINEARISED_HARDWARE = HardwareModel(current_limit=False, voltage_limit=False,
                                    force_noise_N=0.0, force_adc=False, force_range=False,
                                    encoder_bits=18, encoder_rounding=False)

__all__ = ["LINEARISED_HARDWARE", "ClosedLoopMode", "ClosedLoopModes", "GainMargin",
           "Linearisation", "closed_loop_modes", "inner_gain_margin", "modes_along",
           "stable_interval"]


@dataclass(frozen=True)
class ClosedLoopMode:
    """One eigenvalue of the period map.

    Attributes
    ----------
    magnitude : |lambda| [-] (> 1: grows by that factor per sample)
    frequency_hz : |Im ln(lambda)| / (2 pi T) [Hz]
    damping : -Re s / |s| of s = ln(lambda) / T [-] (negative: growing)
    growth_rate : Re s [1/s] (the envelope grows as exp(growth_rate t))
    joints : the joints whose angles move in the mode, largest share first, with their
        share of the mode's joint motion (sum 1)
    """

    magnitude: float
    frequency_hz: float
    damping: float
    growth_rate: float
    joints: tuple[tuple[str, float], ...]

    def describe(self) -> str:
        """One line: frequency, damping, growth, joints."""
        share = ", ".join(f"{n} {100 * w:.0f} %" for n, w in self.joints if w >= 0.1)
        return (f"{self.frequency_hz:.2f} Hz, damping {self.damping:+.3f}, |lambda| "
                f"{self.magnitude:.4f} ({self.growth_rate:+.3g} 1/s); joints: {share}")

    def to_dict(self) -> dict:
        """JSON-ready (|lambda| [-], frequency [Hz], damping [-], growth rate [1/s],
        joint shares [-])."""
        return {"magnitude": self.magnitude, "frequency_hz": self.frequency_hz,
                "damping": self.damping, "growth_rate_per_s": self.growth_rate,
                "joints": {n: w for n, w in self.joints}}


@dataclass(frozen=True, eq=False)
class ClosedLoopModes(Result):
    """The closed loop linearised at one pose (``passed``: every eigenvalue inside the
    unit circle).

    Attributes
    ----------
    q : joint angles of the pose [rad]
    eigenvalues : all eigenvalues of the period map [-]
    modes : the least stable oscillatory or real modes, |lambda| descending (at most 6)
    spectral_radius : max |lambda| [-]
    sample_time : T [s]
    residual : max |period(s*) - s*| over the states, how well (x*, z*) is a fixed point
        (in the states' own units)
    """

    q: np.ndarray
    eigenvalues: np.ndarray
    modes: tuple[ClosedLoopMode, ...]
    spectral_radius: float
    sample_time: float
    residual: float

    @property
    def growth_rate(self) -> float:
        """ln(spectral radius) / T [1/s]: the fastest envelope growth (negative: decay)."""
        return float(np.log(self.spectral_radius) / self.sample_time)

    @property
    def stable(self) -> bool:
        """All eigenvalues inside the unit circle."""
        return self.spectral_radius < 1.0

    @property
    def status(self) -> Status:
        """``PASSED`` when the closed loop is stable, else ``FAILED``."""
        return Status.PASSED if self.stable else Status.FAILED

    def table(self) -> str:
        """The least stable modes, one per line."""
        head = (f"closed loop at q = [{', '.join(f'{v:.3f}' for v in self.q)}] rad: "
                f"spectral radius {self.spectral_radius:.6f}, least stable growth rate "
                f"{self.growth_rate:+.3g} 1/s -> {'stable' if self.stable else 'UNSTABLE'}")
        return "\n".join([head] + [f"  {m.describe()}" for m in self.modes])

    def to_dict(self) -> dict:
        """Pose [rad], spectral radius [-], growth rate [1/s], sample time [s], fixed-point
        residual and the least stable modes (no full eigenvalue list)."""
        return {"status": self.status.value, "stable": self.stable,
                "q_rad": [float(v) for v in self.q],
                "spectral_radius": self.spectral_radius,
                "growth_rate_per_s": self.growth_rate, "sample_time_s": self.sample_time,
                "residual": self.residual, "modes": [m.to_dict() for m in self.modes]}

    def plot(self, path=None, **kw):
        """The eigenvalues in the z-plane with the unit circle, the least stable modes
        marked (:func:`~cdhr_design.plotting.stability.plot_modes`)."""
        from ..plotting.stability import plot_modes

        return plot_modes(self, path, **kw)


#: period map -> the map with its Jacobian, for the last few period maps built (a design
#: linearised again -- the same controllers on the same plant -- reuses it)
_MAPS: OrderedDict[str, ca.Function] = OrderedDict()
_MAPS_KEPT = 4


def _map_with_jacobian(period: ca.Function, ns: int) -> ca.Function:
    """``map(s, rw) -> (period(s, rw), d period / d s)``, kept per period map (keyed by
    the SHA-256 of its serialisation: equal maps, however they were built, share it).

    The Jacobian is the forward derivative of the map in each of the ``ns`` unit
    directions (``period.forward(1)`` mapped over the columns of the identity): the same
    numbers as the symbolic Jacobian (equal to the last bit on the six-joint arm), built in
    0.1 s where the symbolic Jacobian of a six-joint period map took 5 s."""
    key = hashlib.sha256(period.serialize().encode()).hexdigest()
    if key in _MAPS:
        _MAPS.move_to_end(key)
        return _MAPS[key]
    n_rw = period.size1_in(1)
    s = ca.MX.sym("s", ns)
    rw = ca.MX.sym("rw", n_rw)
    out = period(s, rw)
    columns = period.forward(1).map(ns, "serial")
    jac = columns(s, rw, *out, ca.DM.eye(ns), ca.DM.zeros(n_rw, ns))[0]
    fun = ca.Function("map", [s, rw], [out[0], jac])
    _MAPS[key] = fun
    while len(_MAPS) > _MAPS_KEPT:
        _MAPS.popitem(last=False)
    return fun


class Linearisation:
    """The period map of a design on a plant (frictionless drive, linearisable hardware:
    :data:`LINEARISED_HARDWARE`), built
    once and linearised at any pose: :meth:`equilibrium`, :meth:`at`."""

    def __init__(self, design: CascadeDesign, plant: Robot | None, substeps: int,
                 cable_damping_time: float | None = None, system=None):
        from ..simulation.sampled import period_function

        self.design = design
        self.plant = design.robot if plant is None else plant
        if self.plant.n_joints != design.robot.n_joints:
            raise ValidationError(f"plant {self.plant.name} has {self.plant.n_joints} "
                                  f"joints, the design {design.robot.n_joints}")
        #: the structural cable damping of the plant [s]
        self.cable_damping_time = damping_time_of(self.plant, cable_damping_time)
        cable_damping_time = self.cable_damping_time
        if system is None:
            pulleys = design.pulley_tables() or None
            opts = robots.ModelOptions(actuator="torque_mode", friction=False,
                                       cable=robots.cable_model_of(self.plant),
                                       cable_damping_time=cable_damping_time, pulleys=pulleys)
            system = robots.build(self.plant, opts)
        #: the plant model (given: another linearisation's, whose plant step is reused)
        self.system = system
        self.ctrl = CascadeController(design, LINEARISED_HARDWARE)
        self.dt = 1.0 / design.rate
        period = period_function(self.system, self.ctrl.function, self.ctrl.measurements,
                                 self.dt, substeps)
        self.map = _map_with_jacobian(period, self.system.nx + self.ctrl.nz)
        self.n_rw = period.size1_in(1)
        names = list(self.system.state_names)
        n = self.plant.n_joints
        self.q_rows = [names.index(f"chain.q[{i}]") for i in range(n)]
        self.joint_names = tuple(f"J{j}" for j in joint_numbers(design.robot))

    def equilibrium(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(plant state x*, controller state z*, [reference; exogenous]) holding pose
        ``q`` [rad]: the static equilibrium under gravity, the inner controllers at their
        steady state for it, the reference the pose itself."""
        q = np.asarray(q, float).reshape(-1)
        n = self.plant.n_joints
        if q.size != n:
            raise ValidationError(f"pose has {q.size} angles, the robot {n} joints")
        x0, tau0 = rest_state(self.system, self.plant, q)
        ctrl = self.ctrl
        ctrl.hold(tau0 / ctrl.scale)
        z0 = ctrl.initial_state
        z0[ctrl.n_inner:ctrl.n_inner + n] = q          # previous sample: the same pose
        z0[-1] = 1.0                                   # started: velocity estimate on
        rw = np.zeros(self.n_rw)
        rw[:n] = q                                     # reference: hold the pose
        return x0, z0, rw

    def jacobian(self, q, *, with_residual: bool = False):
        """d period / d s at the equilibrium of pose ``q`` [rad] (and, with
        ``with_residual``, max |period(s*) - s*|)."""
        x0, z0, rw = self.equilibrium(q)
        s0 = np.concatenate([x0, z0])
        nxt, jac = self.map(s0, rw)
        jac = np.asarray(jac, float)
        if with_residual:
            return jac, float(np.max(np.abs(np.asarray(nxt, float).ravel() - s0)))
        return jac

    def at(self, q) -> ClosedLoopModes:
        """The modes at pose ``q`` [rad]."""
        q = np.asarray(q, float).reshape(-1)
        jac, residual = self.jacobian(q, with_residual=True)
        lam, vec = np.linalg.eig(jac)
        order = np.argsort(-np.abs(lam))
        modes, seen = [], 0
        for k in order:
            if np.imag(lam[k]) < -1e-12:               # one of each conjugate pair
                continue
            modes.append(self._mode(lam[k], vec[:, k]))
            seen += 1
            if seen == 6:
                break
        return ClosedLoopModes(q=q, eigenvalues=lam, modes=tuple(modes),
                               spectral_radius=float(np.max(np.abs(lam))),
                               sample_time=self.dt, residual=residual)

    def _mode(self, lam: complex, vec: np.ndarray) -> ClosedLoopMode:
        s = np.log(complex(lam)) / self.dt
        mag = abs(s)
        share = np.abs(vec[self.q_rows])
        total = float(share.sum())
        share = share / total if total > 0 else share
        joints = tuple(sorted(zip(self.joint_names, map(float, share), strict=True),
                              key=lambda p: -p[1]))
        return ClosedLoopMode(magnitude=float(abs(lam)),
                              frequency_hz=float(abs(s.imag)) / (2 * np.pi),
                              damping=float(-s.real / mag) if mag > 0 else 1.0,
                              growth_rate=float(s.real), joints=joints)


def closed_loop_modes(design: CascadeDesign, q, *, plant: Robot | None = None,
                      substeps: int = 3,
                      cable_damping_time: float | None = None) -> ClosedLoopModes:
    """The sampled closed loop of ``design`` linearised at the static equilibrium of pose
    ``q`` [rad] (module docstring: sensors without rounding or noise, no limits, the drive
    sliding without friction).

    Parameters
    ----------
    design : the cascade
    q : joint angles [rad]
    plant : the parameter set of the robot (default ``design.robot``)
    substeps : RODAS3 steps per sample in the plant's period map (as the validator)
    cable_damping_time : structural cable damping tau_d [s] (default: the plant's parameter
        set, as the validator)

    Returns
    -------
    ClosedLoopModes
    """
    return Linearisation(design, plant, substeps, cable_damping_time).at(q)


def modes_along(design: CascadeDesign, poses, *, plant: Robot | None = None,
                substeps: int = 3, cable_damping_time: float | None = None,
                progress=None) -> list[ClosedLoopModes]:
    """:func:`closed_loop_modes` at each pose of ``poses`` ((K, n) [rad]), the model and
    its Jacobian built once; ``progress(k, K)`` after each pose."""
    lin = Linearisation(design, plant, substeps, cable_damping_time)
    poses = np.atleast_2d(np.asarray(poses, float))
    out = []
    for k, q in enumerate(poses):
        out.append(lin.at(q))
        if progress is not None:
            progress(k + 1, len(poses))
    return out


#: |lambda| above 1 + this counts as growing (the cables' creep and a free motor give
#: eigenvalues at 1 to within round-off)
UNIT_CIRCLE_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class GainMargin(Result):
    """The range of a uniform scale k of all inner controllers' outputs (C, D -> k C, k D)
    over which the coupled arm is stable (``passed``: stable as designed, k = 1, at every
    pose).

    Attributes
    ----------
    poses : (K, n) the poses checked [rad]
    lower, upper : (K,) per pose, the stable interval of k nearest to 1 (containing it if
        the design is stable there); NaN if no k in the searched range is stable
    scale_max : the largest scale searched
    times : (K,) times of the poses along a path [s], or None
    damping : (K,) least damping ratio of the oscillatory modes at scale 1 [-] (-1: a
        real mode outside the unit circle), or None
    """

    poses: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    scale_max: float
    times: np.ndarray | None = None
    damping: np.ndarray | None = None

    def to_dict(self) -> dict:
        """Per pose and over all poses, JSON-ready (angles [rad], scales and damping [-])."""
        lo, hi = self.interval
        per = []
        for k, q in enumerate(self.poses):
            row = {"q_rad": [float(v) for v in q],
                   "stable_inner_gain_scales": [float(self.lower[k]), float(self.upper[k])]}
            if self.damping is not None:
                row["least_damping"] = float(self.damping[k])
            if self.times is not None:
                row["t_s"] = float(self.times[k])
            per.append(row)
        out = {"stable_as_designed": self.stable_as_designed,
               "stable_inner_gain_scales": [lo, hi], "poses": len(self.poses),
               "per_pose": per}
        if self.damping is not None:
            out["least_damping"] = float(np.min(self.damping))
        return out

    def plot(self, path=None, **kw):
        """The stable band per pose (:func:`~cdhr_design.plotting.stability.plot_gain_margin`)."""
        from ..plotting.stability import plot_gain_margin

        return plot_gain_margin(self, path, **kw)

    @property
    def status(self) -> Status:
        """``PASSED`` when k = 1 is stable at every pose, else ``FAILED``."""
        return Status.PASSED if self.stable_as_designed else Status.FAILED

    def table(self) -> str:
        """:meth:`describe`, then per pose its stable scales (and least damping)."""
        rows = [self.describe(),
                f"  {'pose':>4s} {'t [s]':>8s} {'stable scales [-]':>19s} "
                f"{'least damping':>13s}"]
        for k in range(len(self.poses)):
            t = "-" if self.times is None else f"{self.times[k]:.3g}"
            z = "-" if self.damping is None else f"{self.damping[k]:+.4f}"
            rows.append(f"  {k + 1:4d} {t:>8s} {self.lower[k]:9.3g}-{self.upper[k]:<9.3g} "
                        f"{z:>13s}")
        return "\n".join(rows)

    @property
    def interval(self) -> tuple[float, float]:
        """The scales stable at every pose: (max lower, min upper); empty if lower >
        upper or NaN."""
        return float(np.max(self.lower)), float(np.min(self.upper))

    @property
    def stable_as_designed(self) -> bool:
        """k = 1 is stable at every pose."""
        lo, hi = self.interval
        return bool(lo < 1.0 < hi)

    def describe(self) -> str:
        """One line: the stable range of the inner-gain scale along the poses."""
        lo, hi = self.interval
        n = len(self.poses)
        if not (lo < hi):
            return (f"inner gains: no common stable scale in (0, {self.scale_max:g}] over "
                    f"the {n} poses")
        top = "beyond the searched range" if hi >= self.scale_max else f"{hi:.3g}"
        head = ("stable as designed" if self.stable_as_designed
                else "UNSTABLE as designed")
        return (f"inner gains: {head}; stable at all {n} poses for scales "
                f"{lo:.3g} to {top} x the synthesised gains")


def inner_gain_margin(design: CascadeDesign, poses, *, plant: Robot | None = None,
                      scale_max: float = 4.0, substeps: int = 3,
                      cable_damping_time: float | None = None,
                      times=None, progress=None) -> GainMargin:
    """The range of the uniform inner-gain scale k over which the linearised closed loop
    (as :func:`closed_loop_modes`) has no growing mode, at each pose ((K, n) [rad]).

    The inner controllers enter the period map only through their output, so its
    Jacobian is affine in k: Phi(k) = Phi(1) + (k - 1) (Phi(2) - Phi(1)), exact at the
    equilibrium (which does not depend on k).  Phi is built at k = 1 and 2, the spectral
    radius searched on a grid of 160 values of k in (0, ``scale_max``] (a stable interval
    narrower than its step can be missed), and the ends of the stable interval nearest to
    k = 1 refined by bisection (to 1e-4 relative).  Too little gain is
    unstable too: the arm then hangs on integrating inner loops that react too slowly.
    ``times`` [s], if given, label the poses (figures).

    Returns
    -------
    GainMargin
    """
    poses = np.atleast_2d(np.asarray(poses, float))
    one = Linearisation(design, plant, substeps, cable_damping_time)
    two = Linearisation(design.with_(inner=tuple(c.scaled(2.0) for c in design.inner)),
                        plant, substeps, cable_damping_time, system=one.system)
    from ..synthesis.arm import least_damping

    lower = np.full(len(poses), np.nan)
    upper = np.full(len(poses), np.nan)
    damping = np.full(len(poses), np.nan)
    for k_pose, q in enumerate(poses):
        phi1 = one.jacobian(q)
        damping[k_pose] = least_damping(phi1, one.dt)
        lower[k_pose], upper[k_pose] = stable_interval(phi1, two.jacobian(q) - phi1,
                                                       scale_max)
        if progress is not None:
            progress(k_pose + 1, len(poses))
    return GainMargin(poses=poses, lower=lower, upper=upper, scale_max=float(scale_max),
                      times=None if times is None else np.asarray(times, float),
                      damping=damping)


def stable_interval(phi1: np.ndarray, slope: np.ndarray, scale_max: float,
                    points: int = 160) -> tuple[float, float]:
    """The interval of the gain scale k [-] nearest to 1 in which the discrete closed-loop
    matrix phi1 + (k - 1) slope has no eigenvalue outside the unit circle (beyond
    :data:`UNIT_CIRCLE_TOLERANCE`): ``points`` values of k in (0, ``scale_max``], the
    ends refined by bisection to 1e-4 relative; (NaN, NaN) if none is stable.

    Parameters
    ----------
    phi1 : (m, m) closed-loop matrix at k = 1 [-]
    slope : (m, m) its change per unit of k (Phi(2) - Phi(1): the matrix is affine in k)
    scale_max : largest k searched [-]
    points : grid values of k
    """
    grid = np.linspace(0.0, scale_max, int(points) + 1)[1:]

    def stable(k):
        lam = np.linalg.eigvals(phi1 + (k - 1.0) * slope)
        return bool(np.max(np.abs(lam)) <= 1.0 + UNIT_CIRCLE_TOLERANCE)

    def edge(inside, outside):
        while abs(outside - inside) > 1e-4 * max(inside, outside):
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if stable(mid) else (inside, mid)
        return inside

    # Only the stable run of grid values nearest to k = 1 and its two neighbours decide
    # the result: the grid is evaluated from the value nearest to 1 outwards (in order of
    # distance, the lower one first on a tie, as argmin over the whole grid would pick),
    # and the run is walked to its ends -- the same evaluations at the same k, fewer of them.
    ok: dict[int, bool] = {}

    def ok_at(i):
        if i not in ok:
            ok[i] = stable(grid[i])
        return ok[i]

    dist = np.abs(grid - 1.0)
    near = None
    for i in np.argsort(dist, kind="stable"):
        if ok_at(int(i)):
            near = int(i)
            break
    if near is None:
        return float("nan"), float("nan")
    a = near
    while a > 0 and ok_at(a - 1):
        a -= 1
    b = near
    while b < len(grid) - 1 and ok_at(b + 1):
        b += 1
    lower = edge(grid[a], grid[a - 1] if a > 0 else 0.0)
    upper = grid[b] if b == len(grid) - 1 else edge(grid[b], grid[b + 1])
    return float(lower), float(upper)
