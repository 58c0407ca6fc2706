"""Fig. 1.3 as a computation (section 1.2.2): a plan made on the rigid model and the
elastic-aware optimal plan, both executed open loop on the full elastic model from the
same state.

The inputs a rigid-model planner would send are the inverse dynamics of the kinematic
plan with inextensible cables (:func:`~cdhr_design.trajectory.ocp.feedforward`,
``kinematics="rigid"``); the elastic-aware ones are the OCP's
(:func:`~cdhr_design.trajectory.ocp.plan_optimal`). The study that prints the figure is
``studies/ch1_elasticity.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..models.system import System
from ..results import Check, Result, Status
from ..trajectory.ocp import OcpResult, Resimulation, TrackingReference
from ..trajectory.ocp.feedforward import drive_time_scale, feedforward
from ..trajectory.ocp.grid import dense_grid, hold_function, interval_means
from ..trajectory.ocp.models import drive_limits, execution_model, ocp_model
from ..trajectory.ocp.plan import plan_optimal
from ..trajectory.ocp.reference import as_reference
from ..trajectory.ocp.result import execute_open_loop
from ..trajectory.ocp.statemap import map_state

__all__ = ["ElasticityComparison", "elasticity_comparison"]


@dataclass(frozen=True, eq=False)
class ElasticityComparison(Result):
    """Fig. 1.3 as numbers: a rigid-model plan and the elastic-aware OCP plan, both run
    open loop on the full elastic model from the same state.

    Attributes
    ----------
    reference : TrackingReference
        The task (slowed down by ``time_scale``).
    time_scale : float
        Uniform slow-down of the kinematic plan [-] (the drive's speed, see
        :func:`elasticity_comparison`).
    rigid_inputs : numpy.ndarray
        (N+1, n) voltages of the rigid-model plan [V] at the OCP grid points (held or
        interpolated as the OCP's, see :attr:`OcpResult.hold`).
    rigid, elastic : Resimulation
        The two plans executed on the full model.
    ocp : OcpResult
        The elastic-aware plan.
    factor_path, factor_target : float
        Rigid over elastic-aware RMS deviation along the path and deviation at the
        target [-].

    The comparison passes (:attr:`status`) when the elastic-aware plan is no worse than
    the rigid one along the path and at the target (both factors >= 1, :meth:`checks`).
    """

    reference: TrackingReference
    time_scale: float
    rigid_inputs: np.ndarray
    rigid: Resimulation
    elastic: Resimulation
    ocp: OcpResult
    factor_path: float
    factor_target: float

    def checks(self) -> tuple[Check, ...]:
        """The claim of Fig. 1.3 as requirements: the rigid-model plan deviates at least
        as much as the elastic-aware one, along the path (RMS) and at the target (factors
        >= 1 [-])."""
        return (Check("factor rigid / elastic-aware along the path", 1.0, self.factor_path,
                      "-", ">="),
                Check("factor rigid / elastic-aware at the target", 1.0,
                      self.factor_target, "-", ">="))

    @property
    def status(self) -> Status:
        """``PASSED`` when every :meth:`checks` passes, else ``FAILED``."""
        return Status.PASSED if all(c.passed for c in self.checks()) else Status.FAILED

    def table(self) -> str:
        """The comparison as a text table (deviations in mm)."""
        rows = [("plan", "RMS along path", "max along path", "at target")]
        for name, r in (("rigid model (inverse dynamics)", self.rigid),
                        ("elastic-aware (OCP)", self.elastic)):
            rows.append((name, f"{1e3 * r.rms_deviation:.2f}", f"{1e3 * r.max_deviation:.2f}",
                         f"{1e3 * r.target_deviation:.2f}"))
        rows.append(("factor rigid / elastic-aware", f"{self.factor_path:.1f}", "",
                     f"{self.factor_target:.1f}"))
        width = [max(len(r[i]) for r in rows) for i in range(4)]
        lines = ["  ".join(c.ljust(width[i]) if i == 0 else c.rjust(width[i])
                           for i, c in enumerate(r)) for r in rows]
        lines.insert(1, "-" * len(lines[0]))
        return "end-effector deviation on the full elastic model [mm]\n" + "\n".join(lines)

    def to_dict(self) -> dict:
        """Summary as JSON-ready data (SI units)."""
        return {"reference": self.reference.name, "status": self.status.value,
                "time_scale": self.time_scale,
                "duration_s": self.reference.duration,
                "rigid": {"rms_deviation_m": self.rigid.rms_deviation,
                          "max_deviation_m": self.rigid.max_deviation,
                          "target_deviation_m": self.rigid.target_deviation},
                "elastic_aware": {"rms_deviation_m": self.elastic.rms_deviation,
                                  "max_deviation_m": self.elastic.max_deviation,
                                  "target_deviation_m": self.elastic.target_deviation},
                "factor_path": self.factor_path, "factor_target": self.factor_target,
                "ocp": {k: v for k, v in self.ocp.to_dict().items()
                        if not isinstance(v, list)}}

    def plot(self, path=None, **kw):
        """Fig. 1.3: desired and executed configurations and end-effector paths
        (see :func:`cdhr_design.plotting.ocp.plot_elasticity_comparison`)."""
        from ..plotting.ocp import plot_elasticity_comparison

        return plot_elasticity_comparison(self, path=path, **kw)


def elasticity_comparison(scenario_or_reference, *, plan=None, window=None,
                          time_scale: float | None = None, voltage_fraction: float = 0.75,
                          intervals: int = 100, method: str = "collocation",
                          cable: str = "four_element", system_full: System | None = None,
                          rate: float = 200.0, **ocp_options) -> ElasticityComparison:
    """A plan made on the rigid model and one made on the elastic model, both executed
    open loop on the full elastic model (section 1.2.2, Fig. 1.3).

    A study built on the OCP (:mod:`cdhr_design.trajectory.ocp`); also importable from
    :mod:`cdhr_design.trajectory`.

    (a) Rigid plan: the inverse dynamics of the kinematic plan with inextensible cables
    (:func:`feedforward`, ``kinematics="rigid"``: the nut follows ``J_l q'``, the motor
    supplies the rigid-body torques and the friction of eq. (2.22) at the tensions they cause),
    on the OCP grid (sampled at its points, or averaged over each interval for a
    zero-order hold) and clipped to V_max. (b) The OCP plan
    (:func:`plan_optimal`) on the elastic model. Both start from the same state: at rest
    on the first configuration of the plan, the cables stretched by gravity, and are
    held on the same grid.

    Parameters
    ----------
    scenario_or_reference : Scenario or TrackingReference
    plan : KinematicPlan, optional
        Default ``plan_kinematic(scenario)``.
    window : (float, float), optional
        Part of the plan [s] (before slowing down).
    time_scale : float, optional
        Slow-down of the plan [-]; default :func:`drive_time_scale` (the kinematic plan
        of a scenario may ask for joint speeds beyond the drive's, about 0.035 rad/s at
        48 V on the prototype).
    voltage_fraction : float
        Passed to :func:`drive_time_scale` [-].
    intervals, method, cable : see :func:`plan_optimal`.
    system_full : System, optional
        The robot the plans run on (default :func:`execution_model`).
    rate : float
        Recording rate of the runs [Hz].
    **ocp_options
        Further arguments of :func:`plan_optimal`.

    Returns
    -------
    ElasticityComparison

    Raises
    ------
    OcpError
        If the OCP fails.

    Examples
    --------
    >>> from cdhr_design.trajectory import load_scenario
    >>> cmp = elasticity_comparison(load_scenario("manhole_inspection"))  # doctest: +SKIP
    >>> cmp.factor_path > 10  # doctest: +SKIP
    True
    """
    if ocp_options.get("free_time"):
        raise InputError("the comparison holds both plans on the same grid: free_time is "
                         "not available here")
    ref = as_reference(scenario_or_reference, plan, window)
    model = ocp_model(ref.robot, cable)
    if time_scale is None:
        time_scale = drive_time_scale(ref, model, voltage_fraction=voltage_fraction)
    ref = ref.time_scaled(time_scale)
    res = plan_optimal(ref, system=model, intervals=intervals, method=method, time_scale=1.0,
                       **ocp_options)
    system_full = execution_model(model.robot_model.robot) if system_full is None \
        else system_full
    elastic = res.resimulate(system_full, rate=rate)
    # the rigid planner's voltages on the same grid
    dense = dense_grid(ref, intervals)
    q, qd, _ = ref.joints_at(dense)
    _, u_rigid = feedforward(model, dense, q, qd, kinematics="rigid")
    vmax, _ = drive_limits(model.robot_model.robot)
    if res.hold == "zero":
        held = interval_means(dense, u_rigid, res.t).T
        held = np.vstack([held, held[-1:]])
    else:
        held = np.array([np.interp(res.t, dense, u_rigid[:, i])
                         for i in range(u_rigid.shape[1])]).T
    held = np.clip(held, -vmax, vmax)
    x0 = map_state(res.x[0], model, system_full, res.u[0])
    h = res.final_time / intervals
    per = max(1, math.ceil(rate * h - 1e-9))
    rigid = execute_open_loop(system_full, res.final_time, per / h, x0,
                              hold_function(res.t, held, res.hold),
                              lambda t: ref.ee_at(t)[0], ref.base)
    return ElasticityComparison(
        reference=ref, time_scale=float(time_scale), rigid_inputs=held, rigid=rigid,
        elastic=elastic, ocp=res,
        factor_path=rigid.rms_deviation / max(elastic.rms_deviation, 1e-15),
        factor_target=rigid.target_deviation / max(elastic.target_deviation, 1e-15))
