"""A cheap but real validation function for a sweep: the Table 3.1 check of an inner
force controller on the sampled plant (:func:`inner_loop_metrics`, 0.1-0.4 s per sample),
with its limits under the same metric names (:func:`inner_loop_limits`)."""

from __future__ import annotations

import math

from ...params import Robot

__all__ = ["inner_loop_limits", "inner_loop_metrics"]

#: Metric names of :func:`inner_loop_metrics` -> Requirements attribute and scale.
_INNER = {"ramp_error_N": ("ramp_error_N", 1.0), "dp_response_N": ("dp_response_N", 1.0),
          "ds_response_N": ("ds_response_N", 1.0), "rise_time_s": ("rise_time_s", 1.0),
          "settling_time_s": ("settling_time_s", 1.0), "overshoot_pct": ("overshoot", 100.0)}


def inner_loop_limits(requirements=None) -> dict[str, float]:
    """The Table 3.1 limits under the metric names of :func:`inner_loop_metrics`
    (N, s, %; ``unstable`` <= 0: a stable loop)."""
    from ...synthesis.requirements import Requirements

    req = requirements or Requirements()
    out = {k: scale * getattr(req, attr) for k, (attr, scale) in _INNER.items()}
    out["unstable"] = 0.0
    return out


def inner_loop_metrics(robot: Robot, *, controller, joint: int = 5,
                       requirements=None) -> dict:
    """Table 3.1 figures of an inner force ``controller`` on the real loop plant
    G_p G_a of ``joint`` of ``robot`` (:func:`cdhr_design.synthesis.inner.verify`).

    Parameters
    ----------
    robot : the (sampled) parameter set
    controller : python-control LTI, error [N] -> command [per mille of k_m i_n]
    joint : joint number (1-based, as :func:`~cdhr_design.synthesis.plant.joint_plants`)
    requirements : Table 3.1 by default

    Returns
    -------
    dict: ``ramp_error_N``, ``dp_response_N``, ``ds_response_N`` [N], ``rise_time_s``,
    ``settling_time_s`` [s], ``overshoot_pct`` [%] (all infinite for an unstable loop),
    ``unstable`` (1.0 or 0.0: larger is worse, like the others) and ``passed``.
    """
    from ...synthesis.inner import verify
    from ...synthesis.plant import joint_plants
    from ...synthesis.requirements import Requirements

    req = requirements or Requirements()
    v = verify(controller, joint_plants(robot, joint).loop, req)
    if not v.stable:
        out = dict.fromkeys(_INNER, math.inf)
    else:
        out = dict(zip(_INNER, (c.achieved for c in v.checks), strict=True))
    out["unstable"] = 0.0 if v.stable else 1.0
    out["passed"] = v.passed
    return out
