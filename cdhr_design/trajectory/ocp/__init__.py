"""Optimal control of the elastic robot: a voltage plan that makes the end effector follow
the path (section 1.2.2, Figs. 1.2, 1.3).

A kinematic plan made on the rigid model and executed on the elastic robot deviates: the
cables stretch as the gravity load along the path changes (Fig. 1.3). Here the plan is
computed on the assembled model of eq. (2.40) itself: a direct optimal-control problem (OCP) over
the actuator voltages, solved with CasADi ``Opti`` and IPOPT.

Problem (one interval of the grid ``0 = t_0 < ... < t_N = T`` per input sample; the
voltages held constant on each interval by default, or linear between grid points):

    minimise   w_p (1/T) int |ee - ee_ref|^2 dt / tol_p^2           path deviation
             + |ee(T) - ee_ref(T)|^2 / tol_p^2                       target
             + (|qd(T) - qd_ref(T)|^2 + |s(T)|^2) / tol_w^2           residual vibration
             + w_q (1/T) int |q - q_plan|^2 dt / tol_q^2              redundancy
             + w_u (1/T) int |V / V_max|^2 dt                        effort
             [+ w_T T / T_ref                                         free final time]
    subject to x' = f(x, V) (the System), x(0) = x_0,
               |V| <= V_max, |i| <= i_max, q_min <= q <= q_max, F_1, F_2 >= 0,
               distance(link segment, repulsive sphere) >= radius + safety (all links),
               distance(frame origin, plane) >= safety (all frames),
               [|ee(T) - ee_ref(T)| <= target_tolerance].

``s = J_l^{-1} (v_a - v_j)`` is the cable stretch rate in joint-rate units, so the
vibration term asks the joints to arrive at the reference rate with the cables no longer
stretching. The weights follow Bryson's rule: each term is divided by the square of its
acceptable value (:class:`OcpWeights`). The objective is a sum of squared residuals, so
IPOPT gets the Gauss-Newton Hessian 2 J_r^T J_r by default (``hessian=``).

Transcriptions (``method``): ``"collocation"`` (direct collocation, Radau IIA or Legendre,
degree 3 by default, states at the collocation points are decision variables) and
``"multiple-shooting"`` (the node states only; per interval ``integrator="radau"`` solves
the same implicit collocation step by Newton's method inside a CasADi rootfinder, its
derivatives by the implicit-function theorem; ``"rk4"`` takes explicit RK4 sub-steps).

Multiple shooting evaluates the intervals once per point (:mod:`.shooting`: a kept-point
Callback, the path residuals lifted to variables so that the objective does not call the
intervals); collocation maps its intervals with the constraint Jacobian assembled from
each interval's own SX Jacobian (:mod:`.blockjac`: CasADi's sweeps over the mapped
intervals took 0.8-0.9 s per Jacobian on the spatial robot, the blocks 16 ms); both
transcriptions evaluate the intervals on all cores (``threads``). Measured on the manhole
tasks (N = 100, 2 cores, 2026-12-18, ``benchmarks/bench_ocp.py``): the six-joint planar
task (146 s) 10 iterations, 6.2 s solve + 2.2 s build; the five-joint spatial one 12
iterations, 5.0 s + 2.9 s (18 iterations, 26.8 s + 12.9 s before the block Jacobian, the
METIS ordering and the inverse-dynamics warm start). CasADi's own ``collocation``
integrator in place of the transcription took 69 s on the planar task (Gauss-Newton) and
235 s (exact Hessian).

The model of the OCP (:func:`ocp_model`): the four-element cables of eq. (2.25), the DC motor
with its inductance neglected (``dc_motor_reduced``: the electrical time constant
L_m / R_m is 0.3 ms, below any grid the OCP can afford and far below the 5 ms sample of
the controller), and the screw-nut friction of eq. (2.22) with ``tanh`` in place of ``sign``
(the Karnopp law of the simulator is not differentiable). The friction is kept: it is the
largest torque the motor sees on this robot (for the prototype's preloads about eight
times the lead torque of the cable load), so a plan without it would be wrong by much more
than the elasticity it is meant to correct. Stiff as the motor and friction make the model
(eigenvalues to -4e3 1/s with the default friction band, -4e5 1/s with the simulator's;
undamped cable-link modes up to 211 rad/s), both transcriptions use L-stable implicit
integration by default. The plan is then judged on the full model
(:func:`execution_model`: full DC motor, four-element cables, Karnopp friction) by
:meth:`OcpResult.resimulate`.

Fig. 1.3, a rigid-model plan against this one on the full model, is a study:
:func:`cdhr_design.analysis.elasticity.elasticity_comparison`.

Modules, one job each:

- :mod:`.settings` -- :class:`OcpWeights`, :class:`OcpSettings` (every option of
  :func:`plan_optimal`, documented and checked);
- :mod:`.reference` -- :class:`TrackingReference` (carries the :class:`Robot` object)
  and :func:`tracking_reference`;
- :mod:`.models` -- :func:`ocp_model`, :func:`execution_model`, the drive limits;
- :mod:`.statemap` -- the model's equations solved for states, :func:`map_state`;
- :mod:`.feedforward` -- inverse dynamics (:func:`feedforward`), :func:`drive_time_scale`;
- :mod:`.grid` -- dense grid, input holds and interval means;
- :mod:`.constraints` -- the path constraints as margin groups (link geometry from
  :mod:`cdhr_design.trajectory.geometry`);
- :mod:`.stage`, :mod:`.transcription`, :mod:`.collocation`, :mod:`.shooting` -- the
  per-interval functions and the two transcription objects; :mod:`.kept` and
  :mod:`.blockjac` -- the Callbacks that keep a point's evaluation and assemble the
  collocation Jacobian;
- :mod:`.nlp` -- scaling, residuals, Gauss-Newton Hessian, the IPOPT solve;
- :mod:`.diagnosis` -- :class:`OcpError` and the constraints it names;
- :mod:`.result` -- :class:`OcpResult` and its re-simulation;
- :mod:`.plan` -- :func:`plan_optimal`.
"""

from ..geometry import segment_distance
from .collocation import Collocation
from .constraints import ConstraintGroup, path_groups
from .diagnosis import OcpError
from .feedforward import drive_time_scale, feedforward
from .models import execution_model, ocp_model
from .plan import plan_optimal, transcription_for
from .reference import TrackingReference, tracking_reference
from .result import OcpResult, Resimulation
from .settings import (
    GAUSS_NEWTON_ITERATIONS,
    HESSIANS,
    HOLDS,
    METHODS,
    MS_INTEGRATORS,
    SCHEMES,
    OcpSettings,
    OcpWeights,
)
from .shooting import CachedIntervals, MultipleShooting
from .stage import Stage
from .statemap import map_state
from .transcription import Transcription

__all__ = [
    "GAUSS_NEWTON_ITERATIONS",
    "HESSIANS",
    "HOLDS",
    "METHODS",
    "MS_INTEGRATORS",
    "SCHEMES",
    "CachedIntervals",
    "Collocation",
    "ConstraintGroup",
    "MultipleShooting",
    "OcpError",
    "OcpResult",
    "OcpSettings",
    "OcpWeights",
    "Resimulation",
    "Stage",
    "TrackingReference",
    "Transcription",
    "drive_time_scale",
    "execution_model",
    "feedforward",
    "map_state",
    "ocp_model",
    "path_groups",
    "plan_optimal",
    "segment_distance",
    "tracking_reference",
    "transcription_for",
]

