"""Section 11 of the report, the spatial robot of chapter 5: its HTML, its figures and the
interactive 3-D view (:func:`cdhr_design.export.export_arm`'s self-contained HTML scene).
The data is :class:`~cdhr_design.report.spatial.SpatialSection`."""

from __future__ import annotations

import html
from pathlib import Path

from .tables import html_table

__all__ = ["spatial_figure_jobs", "spatial_html"]

#: configurations drawn in the 3-D figures and the interactive view
POSES = 8


def spatial_figure_jobs(sec, tmp: Path) -> list[tuple[float, object]]:
    """(cost [0.1 CPU-s, as in :func:`cdhr_design.report.html._figure_jobs`], function
    writing into ``tmp``): the 3-D plan, the bench fit (Fig. 5.8), the feed-forward
    comparison (full report) and the HTML 3-D scene."""
    if sec is None:
        return []
    from ..plotting.arm3d import plot_plan_3d

    jobs = [(6, lambda: plot_plan_3d(sec.plan, tmp / "spatial_plan_3d.png", n_poses=POSES)),
            (5, lambda: sec.bench.plot(tmp / "spatial_bench.png"))]
    if sec.feedforward is not None:
        jobs.append((4, lambda: sec.feedforward.plot(tmp / "spatial_feedforward.png")))

    def scene():
        from ..export import export_arm

        scenario = sec.plan.scenario
        export_arm(tmp / "spatial_plan_3d.html", sec.plan.robot, sec.plan.poses(POSES),
                   base=scenario.base,
                   obstacles=tuple(scenario.obstacles) + tuple(getattr(scenario, "solids", ())))

    jobs.append((7, scene))
    if sec.closed_loop is not None:
        jobs.append((5, lambda: sec.closed_loop.plot(tmp / "spatial_closed_loop.png")))
    return jobs


def _mm(v: float) -> str:
    return f"{1e3 * v:.3g}"


def spatial_html(sec) -> str:
    """The section's HTML ('' when the report has none)."""
    if sec is None:
        return ""
    esc = html.escape
    r, b, plan = sec.robot, sec.bench, sec.plan
    modes = html_table(["mode", "frequency [Hz]", "damping ratio [-]"],
                   [(i + 1, f"{f:.4g}", f"{z:.3g}") for i, (f, z) in enumerate(sec.modes)])
    params = html_table(
        ["parameter", "unit", "published (Tables 5.2, 5.3)", "identified, referred to the "
         "rest tension", "|difference|", "published 95 % half-width"],
        [(name, unit, f"{pub:.4g}", f"{refd:.4g}", f"{abs(refd - pub):.2g}", f"{ph:.2g}")
         for name, unit, pub, ph, _tv, _val, _h, refd in b.parameter_rows()])
    fit = html_table(["quantity", "cable 1", "cable 2", "unit"], [
        ("force RMS error, whole run", f"{b.rms_error[0]:.3g}", f"{b.rms_error[1]:.3g}", "N"),
        ("force RMS error, > 1 s from the jumps", f"{b.rms_error_steady[0]:.3g}",
         f"{b.rms_error_steady[1]:.3g}", "N"),
        ("force max error, < 0.5 s from a jump", f"{b.max_error_reversal[0]:.3g}",
         f"{b.max_error_reversal[1]:.3g}", "N"),
        ("filtered log inside the 95 % band", f"{100 * b.coverage[0]:.1f}",
         f"{100 * b.coverage[1]:.1f}", "%")])
    shift = ", ".join(f"{1e3 * v:+.0f}" for v in b.t_shift)
    checkpoints = html_table(
        ["checkpoint", "closest [mm]", "at t [s]", "tolerance [mm]", "reached"],
        [(c.name, _mm(c.distance), f"{c.time:.2f}", _mm(c.tolerance),
          "yes" if c.reached else "NO") for c in plan.checkpoints])
    clear = html_table(["obstacle", "least clearance, planner [mm]",
                    "independent check (every 5 mm) [mm]"],
                   [(name, _mm(plan.min_clearance.get(name, float("nan"))), _mm(v))
                    for name, v in sec.clearance.min_clearance.items()])
    parts = [
        "<h2>11. The spatial robot of chapter 5</h2>",
        f"<p>{esc(r.description)} (<code>{esc(r.name)}</code>; {r.n_joints} gear joints eq. "
        "(5.5), cables through bushings with the coupled routing of eqs. (5.7), (5.8), "
        "harmonic-drive friction eq. (5.1)). Values not in the dissertation are assumptions "
        "stated in the parameter set (module masses, routing distances, preloads sized to "
        f"each joint's gravity load). Full model: {sec.states} states. Rest pose "
        f"q = [{', '.join(f'{v:.4f}' for v in sec.rest_q)}] rad; the least damped "
        "cable-link modes there (actuators holding):</p>", modes,
        "<h3>Gear-joint bench (5.2.2, Figs. 5.7, 5.8)</h3>",
        "<p>The bench's logs simulated with known truth, the harmonic-drive and sliding-cable "
        "friction identified from them as <code>cdhr identify harmonic|bushing</code> does, "
        "then the identified set simulated on the three-set-point trapezoidal trajectory "
        "against the log (<code>studies/ch5_gear_joint.py</code>).</p>", params, fit,
        f"<p>T_shift at the direction changes (simulated minus logged): {shift} ms. "
        f"Friction's share of the motor torque while moving: harmonic drive "
        f"{100 * b.share_harmonic:.1f} %, sliding cables {100 * b.share_bushing:.2f} %.</p>",
        '<img src="spatial_bench.png" alt="bench: identified model against the log">']
    if sec.feedforward is not None:
        ff = sec.feedforward
        parts += [f"<p>Sliding-cable friction eq. (5.13) as feed-forward (future work 6.2): "
                  f"the joint force error RMS falls by {ff.ratio:.3g} x (required at least "
                  f"2 x); over {len(ff.sweep_ratios)} parameter sets drawn from the "
                  f"identified intervals the least ratio is {min(ff.sweep_ratios):.3g} x.</p>",
                  '<img src="spatial_feedforward.png" alt="feed-forward comparison">']
    parts += [
        f"<h3>3-D plan: {esc(plan.scenario.name)}</h3>",
        f"<p>{esc(plan.scenario.description)} Task-priority IK in 3-D "
        f"({esc(plan.method)}, {plan.dt:g} s steps, {plan.t[-1]:.1f} s): every checkpoint "
        f"{'reached' if all(c.reached for c in plan.checkpoints) else 'NOT all reached'}; "
        f"tracking error max {_mm(plan.tracking_max)} mm, RMS {_mm(plan.tracking_rms)} mm; "
        f"plan checks {'passed' if plan.passed else 'FAILED'}. Coordinates of the task are "
        "assumed (stated in the scenario file).</p>", checkpoints, clear,
        '<img src="spatial_plan_3d.png" alt="3-D plan">',
        '<p><a href="spatial_plan_3d.html">Interactive 3-D view</a> of the arm at '
        f"{POSES} poses along the plan with the obstacles (three.js, self-contained).</p>"]
    parts += _ocp_parts(sec)
    return "\n".join(parts)


def _ocp_parts(sec) -> list[str]:
    if sec.fast:
        return ["<p>Quick form: the optimal plan on the elastic model, the whole-arm "
                "design along the path and the closed-loop replay are in the full report "
                "(<code>cdhr report</code>) and in <code>cdhr plan --robot spatial5_concept "
                "--example manhole_inspection_3d --optimise --closed-loop</code>.</p>"]
    o = sec.ocp or {}
    if "error" in o:
        return [f"<p>Optimal plan: <b>not solved</b>: {html.escape(o['error'])}</p>"]
    out = [f"<p>Optimal plan on the elastic model (collocation, N = 100): IPOPT "
           f"{html.escape(o['status'])} in {o['iterations']} iterations, {o['solve_s']:.1f} s "
           f"solve + {o['build_s']:.1f} s build, over {o['duration_s']:.1f} s of motion; "
           f"predicted end-effector deviation RMS {_mm(o['predicted_rms_m'])} mm; executed "
           f"open loop on the full model: RMS {_mm(o['open_loop_rms_m'])} mm, max "
           f"{_mm(o['open_loop_max_m'])} mm, {_mm(o['open_loop_target_m'])} mm at the "
           "target.</p>"]
    if sec.replay_clearance is not None:
        out.append(html_table(["obstacle", "least clearance of the open-loop replay [mm]"],
                          [(k, _mm(v)) for k, v in
                           sec.replay_clearance.min_clearance.items()]))
    if sec.arm is not None:
        a = sec.arm
        out.append("<p>Whole-arm inner-loop design along the path (future work 6.2): "
                   + ("every requirement met" if a["passed"] else "not met: "
                      + html.escape("; ".join(a["failing"]))) + ".</p>")
        if a.get("replay_error"):
            out.append("<p>Closed-loop replay of the optimal plan by that cascade: <b>not "
                       f"run</b>: {html.escape(a['replay_error'])}.</p>")
    c = sec.closed_loop
    if c is not None:
        out += [f"<p>Closed-loop replay of the optimal plan by that cascade (the planned "
                f"cable forces fed forward): end-effector deviation RMS "
                f"{_mm(c.rms_deviation)} mm, max {_mm(c.max_deviation)} mm, "
                f"{_mm(c.target_deviation)} mm at the target, {_mm(c.final_deviation)} mm "
                f"after the rest; the validator's verdict: <b>{c.status.value}</b>"
                + ("" if c.passed else " (missed: " + html.escape("; ".join(
                    f"{m.name} {m.achieved:.3g} {m.unit} against {m.required:.3g}"
                    for m in c.report.failing)) + ")")
                + ".</p>", '<img src="spatial_closed_loop.png" alt="closed-loop replay">']
    return out
