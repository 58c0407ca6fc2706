"""Write the report: index.html, PNG figures and summary.json into a directory."""

from __future__ import annotations

import html
import json
import shutil
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fileio import new_directory
from ..plotting.report_figures import plot_energy_audit, plot_modes, plot_step_response
from .compute import ReportData
from .spatial_html import spatial_figure_jobs, spatial_html
from .tables import html_table


def summary(data: ReportData) -> dict:
    """The machine-readable summary (summary.json)."""
    r = data.robot
    step = data.step
    return {
        "robot": r.name,
        "source": r.source,
        "n_joints": r.n_joints,
        "rest_pose_rad": data.rest_pose.tolist(),
        "rest_cable_forces_N": {k: v.tolist() for k, v in data.rest_forces.items()},
        "modes": [{"eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                   "natural_frequency_rad_s": m.natural_frequency,
                   "frequency_Hz": m.frequency_hz, "damping": m.damping,
                   "dominant_states": list(m.dominant_states)}
                  for m in data.modes.modes],
        "step": {"joint": step.joint + 1, "voltage_V": step.voltage,
                 "t_on_s": step.t_on, "t_off_s": step.t_off,
                 "friction_law": step.friction_law,
                 "final_joint_angles_rad": step.result.outputs["chain.q"][-1].tolist(),
                 "peak_current_A": float(np.abs(step.result.output("actuator.current")).max()),
                 "energy_audit_relative_error": step.audit.relative_error,
                 "real_time_factor": step.result.real_time_factor},
        "power_balance": [{"variant": v.variant, "states": v.states,
                           "samples": v.check.samples,
                           "max_relative_error": v.check.max_relative_error,
                           "passed_1e-9": v.check.passed} for v in data.variants],
        "identification": {
            run.fit.kind: {"fit": run.fit.to_dict(), "truth": run.truth,
                           "truth_inside_ci95": {n: bool(run.fit.interval(n)[0] <= run.truth[n]
                                                         <= run.fit.interval(n)[1])
                                                 for n in run.fit.names if n in run.truth}}
            for run in data.identification},
        "cable_damping": [c.to_dict() for c in data.cable_damping],
        "pulleys": {title: {m: {"feasible": rep[m].feasible,
                                "max_abs_error_Nm": rep[m].max_abs_error}
                            for m in ("analytic", "convex", "refined")}
                    for title, rep in data.pulleys},
        "inner_loops": {f"J{d.joint}": {
            "gamma_achieved": d.synthesis.gamma_achieved, "order_full": d.full.nstates,
            "order_reduced": d.reduced.nstates, "passed": d.passed,
            "verification": d.verification_reduced.to_dict(),
            "verification_full": d.verification_full.to_dict(),
            "parameter_box": d.robust.to_dict() if d.robust else None}
            for d in data.inner_loops},
        "validation": None if not data.validation else {
            "two_link_rig": data.validation["nominal"].to_dict(),
            "two_link_rig_arm_design": (data.validation["arm_nominal"].to_dict()
                                        if data.validation.get("arm_nominal") is not None
                                        else None),
            "two_link_rig_with_J5_pulley": data.validation["with_pulley"].to_dict(),
            "closed_loop_robustness": data.validation["closed_loop_robustness"].to_dict(),
            "six_joint": (data.validation["six_joint"].to_dict()
                          if data.validation.get("six_joint") is not None else None)},
        "trajectory": None if not data.trajectory else {
            "plan": data.trajectory["plan"].to_dict(),
            "elasticity_comparison": data.trajectory["comparison"].to_dict(),
            "closed_loop": (data.trajectory["closed_loop"].to_dict()
                            if data.trajectory.get("closed_loop") is not None else None),
            "arm_design": (data.trajectory["arm"].to_dict()
                           if data.trajectory.get("arm") is not None else None),
            "closed_loop_arm": (data.trajectory["closed_loop_arm"].to_dict()
                                if data.trajectory.get("closed_loop_arm") is not None
                                else None)},
        "gripper": None if data.gripper is None else data.gripper.to_dict(),
        "spatial": None if data.spatial is None else data.spatial.to_dict(),
        "timings_s": data.timings,
        "from_result_cache": list(data.cached),
    }


#: written into every report directory: only a directory carrying it is ever replaced
MARKER = ".cdhr-report"


class ReportTargetError(InputError):
    """The output directory of a report exists and is not one a report wrote."""


def check_target(out_dir: str | Path) -> Path:
    """``out_dir`` as a Path if a report may be written there: absent, an empty
    directory, or a directory an earlier report wrote (it carries :data:`MARKER`).

    Raises
    ------
    ReportTargetError
        Naming the path, for a file or any other non-empty directory: a report never
        deletes what it did not write.
    """
    out = Path(out_dir)
    if not out.exists():
        return out
    if not out.is_dir():
        raise ReportTargetError(f"{out}: exists and is not a directory; the report needs "
                                "a directory (choose another --out)")
    if (out / MARKER).is_file() or not any(out.iterdir()):
        return out
    raise ReportTargetError(f"{out}: not empty and not written by cdhr report (no {MARKER} "
                            "in it); refusing to replace it: choose another --out")


def write_report(data: ReportData, out_dir: str | Path) -> Path:
    """Write the report into ``out_dir`` (created; replaced only when complete, and only
    if :func:`check_target` allows it).

    Returns the path of ``index.html``.
    """
    out = check_target(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = new_directory(out.parent, ".report-")       # 0o777 & ~umask, not mkdtemp's 0700
    try:
        _draw(_kept(data, tmp))
        (tmp / "summary.json").write_text(json.dumps(summary(data), indent=2))
        (tmp / "index.html").write_text(_html(data))
        (tmp / MARKER).write_text("written by cdhr report; this directory is replaced by "
                                  "the next report written here\n")
        if out.exists():
            check_target(out)                          # still ours (or empty)
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out / "index.html"


def _figure_jobs(data: ReportData, tmp: Path) -> list[tuple[float, str, object]]:
    """The report's figures as (cost, the section whose result they draw, function
    drawing them into ``tmp``).  The cost is the CPU time drawing it took in tenths of a
    second (measured on the quick form, 2026-12-18), by which :func:`_draw` shares the
    figures between two processes."""
    jobs = [(4, "step_simulation",
             lambda: plot_step_response(data.step, tmp / "step_response.png")),
            (2, "rest_pose_and_modes", lambda: plot_modes(data.modes, tmp / "modes.png")),
            (2, "step_simulation",
             lambda: plot_energy_audit(data.step.audit, tmp / "energy_audit.png"))]
    for run in data.identification:
        jobs.append((3, "identification",
                     lambda run=run: run.fit.plot(tmp / f"identification_{run.fit.kind}.png")))
    if data.pulleys:
        from ..plotting.pulley import plot_constraints, plot_profiles, plot_torque

        for k, (_title, rep) in enumerate(data.pulleys):
            for name, fn, cost in (("profiles", plot_profiles, 3), ("torque", plot_torque, 2),
                                   ("constraints", plot_constraints, 5)):
                jobs.append((cost, "pulleys",
                             lambda rep=rep, fn=fn, f=f"pulley_{k}_{name}.png": fn(rep, tmp / f)))
    if data.inner_loops:
        from ..plotting.synthesis import plot_inner_loop

        for d in data.inner_loops:
            jobs.append((8, "inner_loops", lambda d=d: plot_inner_loop(d, tmp)))
    if data.validation:
        v = data.validation
        jobs += [(5, "validation", lambda: v["nominal"].plot(tmp / "validation_rig.png")),
                 (4, "validation",
                  lambda: v["with_pulley"].plot(tmp / "validation_rig_pulley.png")),
                 (19, "validation", lambda: v["closed_loop_robustness"].plot(
                     tmp / "robustness_closed_loop.png"))]
        if v.get("six_joint") is not None:
            jobs.append((14, "validation",
                         lambda: v["six_joint"].plot(tmp / "validation_six_joint.png")))
        if v.get("arm_nominal") is not None:
            jobs.append((5, "validation",
                         lambda: v["arm_nominal"].plot(tmp / "validation_rig_arm.png")))
    if data.gripper is not None:
        jobs.append((3, "gripper", lambda: data.gripper.plot(tmp / "gripper.png")))
    jobs += [(cost, "spatial", fn) for cost, fn in spatial_figure_jobs(data.spatial, tmp)]
    if data.trajectory:
        t = data.trajectory
        for kind in ("scenario", "strip"):
            jobs.append((2.5, "trajectory",
                         lambda kind=kind: t["plan"].plot(kind, tmp / f"plan_{kind}.png")))
        jobs.append((4, "trajectory",
                     lambda: t["comparison"].plot(path=tmp / "elasticity.png")))
        closed = t.get("closed_loop")
        if closed is not None and closed.gain_margin is not None:
            jobs.append((1, "trajectory", lambda: closed.gain_margin.plot(
                tmp / "closed_loop_gain_margin.png",
                title="per-joint design (chapter 3) linearised along the plan")))
        arm_closed = t.get("closed_loop_arm")
        if arm_closed is not None and arm_closed.gain_margin is not None:
            jobs.append((1, "trajectory", lambda: arm_closed.gain_margin.plot(
                tmp / "closed_loop_arm_gain_margin.png",
                title="arm design linearised along the plan")))
        if t.get("arm") is not None:
            jobs.append((2, "trajectory", lambda: t["arm"].plot(tmp / "arm_design.png")))
    return jobs


def _kept(data: ReportData, tmp: Path) -> list[tuple[float, object]]:
    """The figure jobs through the figure cache (:func:`~cdhr_design.result_cache.
    store_files`): a figure of a section whose result came from the result cache is copied
    from the files kept under that result's key when they are there; every figure drawn
    from a result with a key is drawn into its own directory and kept.  Job k of a section
    is named by k (the job list follows from the results alone)."""
    from ..result_cache import store_files, stored_files

    jobs = _figure_jobs(data, tmp)
    count: dict[str, int] = {}
    out = []
    for i, (cost, sec, fn) in enumerate(jobs):
        k = count[sec] = count.get(sec, -1) + 1
        key = data.keys.get(sec)
        if key is None:
            out.append((cost, fn))
            continue

        def job(i=i, name=f"figures.{sec}.{k}", key=key, hit=sec in data.cached):
            have = stored_files(name, key) if hit else None
            if have is not None:
                for f in have:
                    shutil.copyfile(f, tmp / f.name)
                return
            own = tmp / f".figure-{i}"
            own.mkdir()
            _figure_jobs(data, own)[i][2]()
            made = sorted(own.iterdir())
            store_files(name, key, made)
            for f in made:
                f.replace(tmp / f.name)
            own.rmdir()

        out.append((0.05 if sec in data.cached else cost, job))
    return out


def _draw_all(jobs) -> None:
    import matplotlib.pyplot as plt

    for _cost, job in jobs:
        job()
        plt.close("all")


def _draw(jobs: list[tuple[float, object]]) -> None:
    """Draw the figures, half of the work in a forked process when two cores or more are
    available (the child inherits the results in memory: nothing is pickled) and the
    platform forks; a figure that fails in the child fails the report."""
    import multiprocessing as mp

    from ..cores import available_cores

    if available_cores() < 2 or "fork" not in mp.get_all_start_methods() or \
            sum(c for c, _ in jobs) < 10:
        _draw_all(jobs)
        return
    mine, theirs, load = [], [], [0.0, 0.0]
    for job in sorted(jobs, key=lambda j: -j[0]):          # greedy balance by cost
        side = 0 if load[0] <= load[1] else 1
        (mine if side == 0 else theirs).append(job)
        load[side] += job[0]
    child = mp.get_context("fork").Process(target=_draw_all, args=(theirs,),
                                           name="cdhr-report-figures")
    child.start()
    try:
        _draw_all(mine)
    finally:
        child.join()
    if child.exitcode != 0:
        raise RuntimeError(f"drawing the report's figures failed in the worker process "
                           f"(exit code {child.exitcode}; its traceback is above)")


def _html(data: ReportData) -> str:
    r = data.robot
    s = data.step
    esc = html.escape
    params = html_table(["section", "parameter", "value (SI)", "unit", "description"],
                    [(p.section, p.name, p.value, p.unit, p.description)
                     for p in data.parameters])
    osc = data.modes.oscillatory_modes
    modes = html_table(["mode", "natural frequency [rad/s]", "[Hz]", "damping ratio",
                    "dominant states"],
                   [(i + 1, f"{m.natural_frequency:.4g}", f"{m.frequency_hz:.4g}",
                     f"{m.damping:.3g}", ", ".join(m.dominant_states))
                    for i, m in enumerate(osc)])
    others = html_table(["eigenvalue [1/s]", "dominant states"],
                    [(f"{m.eigenvalue.real:.4g}", ", ".join(m.dominant_states))
                     for m in data.modes.modes if not m.oscillatory])
    pb = html_table(["assembly variant", "states", "samples", "max relative error",
                 "holds to 1e-9"],
                [(v.variant, v.states, v.check.samples, f"{v.check.max_relative_error:.2e}",
                  "yes" if v.check.passed else "NO") for v in data.variants])
    q_rest = ", ".join(f"{v:.4f}" for v in data.rest_pose)
    forces = ", ".join(f"{v:.1f}" for v in data.rest_forces["F1"])
    law = ("Karnopp stick-slip form of eq. (2.22) (exact eq. (2.22) outside "
           "|omega_m| < 0.01 rad/s; inside, the drive sticks up to the breakaway torques of "
           "eq. (2.22)). The exact sign "
           "law makes the non-back-drivable drive chatter at rest and CVODES stops with "
           "CV_TOO_MUCH_WORK." if s.friction_law == "karnopp" else
           "the exact friction law of the parameter set")
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>cdhr report: {esc(r.name)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;}}
table{{border-collapse:collapse;font-size:0.85em;margin:1em 0;}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top;}}
th{{background:#eee;}} img{{max-width:100%;}} code{{background:#f4f4f4;}}</style></head>
<body>
<h1>cdhr_design report: {esc(r.name)}</h1>
<p>{esc(r.description)}. Source: {esc(r.source)}.</p>
{_fast_note(data)}
<h2>1. Parameters</h2>
<p>Values in SI as loaded from the parameter set (key suffixes in the TOML give the
table units). Notes of the set:</p><pre>{esc(r.notes.strip())}</pre>
{params}
<h2>2. Linearised modes at the rest pose</h2>
<p>Rest pose under gravity (equilibrium of the full model eq. (2.40), four-element cables,
DC motors with their screw-nut drives holding): q = [{q_rest}] rad, cable tensions
F1 = F2 = [{forces}] N (the preloads; the cable creep of the four-element model leaves no
other equilibrium than the one where gravity needs no cable force). Linearised with the
exact friction law: at rest the non-back-drivable screw holds each motor, so the
oscillatory modes are the cable-link modes with the actuators locked.</p>
{modes}
<img src="modes.png" alt="modes">
<details><summary>Non-oscillatory modes (electrical, motor, cable creep, slow drift)</summary>
{others}</details>
{_cable_damping_html(data)}
<h2>3. Open-loop voltage step</h2>
<p>{s.voltage:g} V on actuator J{s.joint + 1} during [{s.t_on:g}, {s.t_off:g}] s from the
rest pose; integrated with CVODES (BDF) at a 1 kHz zero-order hold. Screw-nut friction:
{esc(law)} Simulated {s.result.t[-1]:g} s in {s.result.wall_time:.2f} s
(real-time factor {s.result.real_time_factor:.1f}).</p>
<img src="step_response.png" alt="step response">
<h2>4. Power balance</h2>
<p>Along the step run, stored energy change against supplied minus dissipated energy
(integrated as quadratures with the states): maximum relative residual
{s.audit.relative_error:.2e}.</p>
<img src="energy_audit.png" alt="energy audit">
<p>Pointwise check dH/dt = P_supplied - P_dissipated at random physical states and inputs,
for every assembly variant of this robot (error relative to the largest power flowing):</p>
{pb}
{_identification_html(data)}
{_pulley_html(data)}
{_inner_html(data)}
{_validation_html(data)}
{_trajectory_html(data)}
{_gripper_html(data)}
{spatial_html(data.spatial)}
<p>Timings [s]: {esc(json.dumps({k: round(v, 3) for k, v in data.timings.items()}))}\
{_cached_note(data)}</p>
</body></html>
"""


def _cable_damping_html(data: ReportData) -> str:
    if not data.cable_damping:
        return ""
    esc = html.escape
    mat = data.robot.cable_material
    lo, hi = mat.damping_interval
    used = (f"{mat.damping_note()}. The validator, the linearised closed loop and the "
            f"robustness sweeps use tau_d = {mat.damping_time:.3g} s; the whole-arm design "
            f"holds over {lo:.3g}-{hi:.3g} s; a sweep samples tau_d over that interval."
            if mat.damping_time is not None else
            f"{mat.damping_note()}: the validator runs the published model.")
    rows = []
    for run in data.cable_damping:
        for m in run.models:
            z, f = m.least
            rows.append((run.robot, m.model, f"{m.tau_d:.3g}", f"{z:.3g}", f"{f:.3g}",
                         ", ".join(f"{fr:.3g} Hz ({100 * d:.2g} %)"
                                   for fr, d in zip(m.frequencies_hz[:3], m.damping[:3],
                                                    strict=True))))
        if not run.models:
            rows.append((run.robot, "-", "-", "-", "-", esc(run.note)))
        for h in run.hysteresis:
            rows.append((run.robot, f"Bouc-Wen at strain amplitude {h['amplitude']:.0e}",
                         "-", f"{h['zeta']:.3g}", "-", "cable's own equivalent ratio"))
    return "\n".join([
        "<h3>Damping of the cable-link modes by cable damping model</h3>",
        f"<p>{esc(used)} Each built-in robot at its rest pose, the validator's plant "
        "(torque-mode drivers, no friction) linearised; oscillatory modes above 1 Hz "
        "(<code>validation/damping.py</code>). The four-element model alone leaves them "
        "almost undamped; the structural damping is what decides the coupled stability "
        "(<code>studies/ch2_cable_damping.py</code>).</p>",
        html_table(["robot", "damping model", "tau_d [s]", "least zeta [-]", "at [Hz]",
                "lowest modes (zeta)"], rows)])


def _identification_html(data: ReportData) -> str:
    if not data.identification:
        return ""
    esc = html.escape
    parts = ["<h2>5. Identification on simulated bench logs</h2>",
             "<p>Logs simulated with the package's models and the spec's parameters "
             "(Table A.2 cable samples drawn with the table's spread, Table 5.2, Table 5.3 "
             "on the gear-joint bench of Table A.5), with sensor noise; identified as in "
             "appendix A.1 and section 5.2 (<code>cdhr simulate-bench</code> and "
             "<code>cdhr identify</code> do the same from the command line).</p>"]
    for run in data.identification:
        f = run.fit
        rows = []
        for i, n in enumerate(f.names):
            if n not in run.truth:           # nuisance parameters (offsets)
                continue
            lo, hi = f.ci95[i]
            t = run.truth[n]
            rows.append((n, f"{t:.5g}", f"{f.values[i]:.5g}", f"[{lo:.5g}, {hi:.5g}]",
                         f.units[i], "yes" if lo <= t <= hi else "no"))
        parts += [f"<h3>{esc(f.title)}</h3>",
                  f"<p>{run.logs} log(s), {run.rows} rows each.</p>",
                  f"<pre>{esc(f.table())}</pre>",
                  html_table(["parameter", "true", "identified", "95 % interval", "unit",
                          "truth inside"], rows),
                  f'<img src="identification_{f.kind}.png" alt="{esc(f.kind)} fit">']
    return "\n".join(parts)


def _pulley_html(data: ReportData) -> str:
    if not data.pulleys:
        return ""
    parts = ["<h2>6. Gravity-compensating pulleys</h2>",
             "<p>Each design is verified from its manufactured outline alone (cable tangent, "
             "spring elongation and torque recomputed over the range); 'refined' is the "
             "sequential-convex improvement over the paper's convex design "
             "(<code>cdhr pulley design</code> exports STL/DXF).</p>"]
    for k, (title, rep) in enumerate(data.pulleys):
        rows = []
        for m in ("analytic", "convex", "refined"):
            r = rep[m]
            fails = "; ".join(f"pulley {f.pulley} {f.kind} at {f.design_angle_rad:.3f} rad"
                              for f in r.failures) or "-"
            err = "-" if not r.feasible else f"{r.max_abs_error:.3g}"
            rows.append((m, "yes" if r.feasible else "no", err, fails))
        extra = ""
        if getattr(rep, "robot", None) is not None:
            extra = f"<p>{html.escape(rep.robot.describe())}</p>"
        parts += [f"<h3>{html.escape(title)}</h3>", extra,
                  html_table(["method", "feasible", "max |error| [N m]", "failures"], rows),
                  f'<img src="pulley_{k}_profiles.png" alt="profiles">',
                  f'<img src="pulley_{k}_torque.png" alt="torque">',
                  f'<img src="pulley_{k}_constraints.png" alt="constraints">']
    return "\n".join(parts)


def _inner_html(data: ReportData) -> str:
    if not data.inner_loops:
        return ""
    esc = html.escape
    parts = ["<h2>7. Inner force loop (H-infinity, LMI)</h2>",
             "<p>Mixed-sensitivity design of Fig. 3.4 with weights derived from the Table 3.1 "
             "requirements, synthesised by LMIs (cvxpy + Clarabel), reduced, and verified on "
             "the real plant G_p G_a linearised from the models and over the Table A.2 "
             "cable-parameter box (<code>cdhr synth inner</code> exports JSON and a C "
             "header).</p>"]
    for d in data.inner_loops:
        rows = [(c.name, f"{c.required:.4g}", f"{d.verification_full.checks[i].achieved:.4g}",
                 f"{c.achieved:.4g}",
                 f"{d.robust.worst[i].achieved:.4g}" if d.robust else "-", c.unit,
                 "yes" if c.passed and (d.robust is None or d.robust.worst[i].passed)
                 else "NO")
                for i, c in enumerate(d.verification_reduced.checks)]
        parts += [f"<h3>Joint {d.joint}: gamma {d.synthesis.gamma_achieved:.4g}, "
                  f"{d.full.nstates} -> {d.reduced.nstates} states</h3>",
                  html_table(["requirement", "required", "full", "reduced", "box worst", "unit",
                          "pass"], rows),
                  "<ul>" + "".join(f"<li>{esc(n)}</li>" for n in d.notes) + "</ul>",
                  f'<img src="inner_J{d.joint}_step.png" alt="step J{d.joint}">',
                  f'<img src="inner_J{d.joint}_frequency.png" alt="frequency J{d.joint}">']
    return "\n".join(parts)


def _validation_html(data: ReportData) -> str:
    v = data.validation
    if not v:
        return ""
    esc = html.escape
    nom, pul, cl = v["nominal"], v["with_pulley"], v["closed_loop_robustness"]
    rows = [(m.name, f"{m.achieved:.4g}", f"{pul.value(m.name):.4g}", f"{m.required:.4g}",
             m.unit,
             "yes" if m.passed else "NO") for m in nom.metrics]
    parts = ["<h2>8. Closed-loop validation (two-link rig: joints 5 and 6)</h2>",
             "<p>The inner controllers of section 7 (discretised at 200 Hz) and the outer "
             "PD + gravity gains eq. (B.13) (eq. (3.16) as printed) on the nonlinear model: "
             "four-element cables, screw-nut friction, drivers with the 48 V limit, sensor "
             "noise and quantisation; the Table 3.2 move, without and with a gravity-compensating "
             f"pulley pair on J5 (torque error {v['pulley_error_Nm']:.3g} N m). "
             "<code>cdhr validate</code> runs it from the command line.</p>",
             f"<p><b>{'PASSED' if nom.passed else 'FAILED'}</b> against the default "
             "requirements (Table 3.2's experimental figures rounded up)"
             + ("" if nom.passed else ": " + esc(", ".join(m.name for m in nom.failing)))
             + ". See <code>studies/ch3_cascade.py</code> for the comparison with Table 3.2 "
             "and why the position errors are larger than published.</p>",
             html_table(["metric", "without pulleys", "with J5 pair", "limit", "unit",
                     "pass (without)"], rows),
             "<ul>" + "".join(f"<li>{esc(n)}</li>" for n in nom.notes) + "</ul>",
             '<img src="validation_rig.png" alt="validation">',
             '<img src="validation_rig_pulley.png" alt="validation with pulley">',
             *_rig_arm_html(v),
             "<h3>Closed loop over the parameter uncertainty</h3>",
             f"<p>The Table 3.2 move validated as above on {cl.n} plants drawn uniformly "
             "from the Table A.2 cable box (the controllers keep the nominal parameters); "
             "<code>cdhr robustness</code> runs such sweeps on a process pool or a Dask "
             "cluster.</p>",
             f"<pre>{esc(cl.table())}</pre>",
             '<img src="robustness_closed_loop.png" alt="closed-loop robustness">']
    six = v.get("six_joint")
    if six is not None:
        parts += ["<h3>Six-joint prototype under the cascade</h3>",
                  "<p>Every joint with its synthesised inner loop and the B.13 outer gains; "
                  "from the hanging pose all joints move by 0.1 rad (0.01 rad/s). "
                  "<code>studies/ch1_six_joint_cascade.py</code> adds the end-effector "
                  "deviation.</p>",
                  f"<pre>{esc(six.table())}</pre>",
                  '<img src="validation_six_joint.png" alt="six-joint validation">']
    return "\n".join(parts)


def _rig_arm_html(v: dict) -> list[str]:
    """Section 8's rig under the toolkit's arm design (not in the quick form)."""
    arm, run = v.get("arm"), v.get("arm_nominal")
    if arm is None or run is None:
        return []
    esc = html.escape
    kp, kd = arm.design.outer.K_P[0, 0], arm.design.outer.K_D[0, 0]
    return ["<h3>The same move with the arm-designed cascade</h3>",
            "<p><code>cdhr synth arm --robot two_link_rig</code>: the inner loops tuned on "
            "the coupled rig linearised along the move and around it, over the cable "
            f"damping range {arm.damping_range[0]:g}-{arm.damping_range[1]:g} s, with Table "
            f"3.1 kept on each joint; the outer stiffness K_P = {kp:.4g} N/rad from the "
            "requirements (twice the force-error allowance over the position-error "
            f"allowance), K_D = sqrt(2 K_P) = {kd:.4g} N s/m (B.13's ratio).</p>",
            f"<p><b>{'PASSED' if run.passed else 'FAILED'}</b> against the same "
            "requirements" + ("" if run.passed else ": " + esc(", ".join(
                m.name for m in run.failing))) + ".</p>",
            f"<pre>{esc(run.table())}</pre>",
            '<img src="validation_rig_arm.png" alt="validation, arm design">']


def _cached_note(data: ReportData) -> str:
    """Which sections were taken from the result cache (same robot, options and source)."""
    if not data.cached:
        return ""
    return (". From the result cache (same parameter set, options and toolkit source as an "
            "earlier run; <code>cdhr report --no-cache</code> recomputes): "
            + html.escape(", ".join(n.replace("_", " ") for n in data.cached)))


def _gripper_html(data: ReportData) -> str:
    """Section 10: the hydraulic gripper of section 6.2 grasping during a move."""
    g = data.gripper
    if g is None:
        return ""
    esc = html.escape
    p, st = g.parameters, g.static
    rows = [("supply pressure p_s", f"{p.supply_pressure / 1e6:.4g}", "MPa"),
            ("bore / piston area", f"{p.bore * 1e3:.4g} / {p.piston_area * 1e6:.4g}",
             "mm / mm^2"),
            ("static grasp p A - k_s (gap + delta)", f"{st.force:.5g}", "N"),
            ("p_s A - spring (no leakage)", f"{st.simple_force:.5g}", "N"),
            ("held grasp force (simulated)", f"{g.held_force:.5g}", "N"),
            ("relative difference", f"{g.force_error:.2e}", "-"),
            ("energy audit (relative)", f"{g.audit.relative_error:.2e}", "-"),
            ("pointwise power balance (relative)",
             f"{g.pointwise.max_relative_error:.2e}", "-"),
            ("joint excursion (peak-to-peak)",
             ", ".join(f"{v:.3g}" for v in g.joint_excursion), "rad")]
    return "\n".join([
        "<h2>10. Hydraulic gripper at the end effector (section 6.2)</h2>",
        f"<p>A single-acting cylinder gripper drawn as a bond graph "
        "(<code>models/bondgraph/gripper.py</code>; every parameter an assumption stated "
        "in <code>hydraulic_gripper.toml</code>): pressure source, valve as a modulated "
        "resistor, fluid compliance V/beta, leakage, the cylinder as a TF to the jaw, jaw "
        "mass, guide friction, return spring, one-sided contact with the object. Its body "
        f"rides on the last link of {esc(g.robot)}; the jaw's reaction enters the chain's "
        "torque port through an MTF with the tool-axis Jacobian. The valve opens at "
        f"{g.t_valve:g} s, the motors get {g.voltage:g} V during [{g.move[0]:g}, "
        f"{g.move[1]:g}] s; CVODES at rtol 1e-13 (<code>studies/ch6_gripper.py</code>). "
        f"<b>{'PASSED' if g.passed else 'FAILED'}</b>.</p>",
        html_table(["quantity", "value", "unit"], rows),
        "<p>Simplifications:</p><ul>" + "".join(f"<li>{esc(x)}</li>"
                                                for x in g.simplifications) + "</ul>",
        '<img src="gripper.png" alt="grasp during a move">'])


def _fast_note(data: ReportData) -> str:
    if not getattr(data, "fast", False):
        return ""
    return ("<p><b>Quick form</b> (<code>cdhr report --fast</code>): shorter simulations, "
            "fewer power-balance and sweep samples, 101-point pulley grids, the inner loops "
            "by the Riccati path alone and verified on the nominal plant only, 0.05 rad "
            "validation moves, the first 5 s of the plan with N = 10 for the optimal plan, "
            "no arm designs and no closed-loop replay, the gripper on the two-link rig, the "
            "spatial robot without its optimal plan and closed loop. "
            "Run <code>cdhr report</code> for the full report.</p>")


def _closed_loop_html(t: dict) -> list[str]:
    """Section 9's closed-loop part: the per-joint and the arm design side by side."""
    esc = html.escape
    closed, arm, arm_closed = t.get("closed_loop"), t.get("arm"), t.get("closed_loop_arm")
    if closed is None:
        return []
    out = ["<h3>The optimal plan followed in closed loop: per-joint and arm design</h3>",
           "<p>The elastic-aware plan's joint path as the reference of the six-joint cascade "
           "on the validator's model, by two designs. <b>Per-joint</b> (chapter 3): each "
           "inner loop synthesised on its own joint with the link held, B.13 outer gains. "
           "<b>Arm design</b> (<code>cdhr synth arm --scenario manhole_inspection</code>): "
           "the same per-joint loops as the start, tuned on the coupled arm linearised at 11 "
           "poses of the path and 8 across its joint limits, at both ends of the cable "
           "damping range, Table 3.1 kept on every joint, outer stiffness from the "
           "requirements. Each closed loop is also linearised along the path (the "
           "validator's sampled loop without limits and quantisation, the drive sliding "
           "without friction: <code>cdhr validate --modes</code>).</p>"]
    rows = []
    for label, run in (("per-joint (chapter 3, B.13)", closed),
                       ("arm design", arm_closed)):
        if run is None:
            continue
        rep = run.report
        peak = max((m.achieved for m in rep.metrics if m.name.startswith("peak current")),
                   default=float("nan"))
        i_max = max((m.required for m in rep.metrics if m.name.startswith("peak current")),
                    default=float("nan"))
        band = "-"
        if run.gain_margin is not None:
            lo, hi = run.gain_margin.interval
            band = f"{lo:.3g}-{hi:.3g}" + ("" if run.gain_margin.stable_as_designed
                                             else " (unstable as designed)")
        rows.append((label, band, f"{1e3 * run.rms_deviation:.2f}",
                     f"{1e3 * run.max_deviation:.2f}", f"{1e3 * run.target_deviation:.2f}",
                     f"{peak:.3g} / {i_max:.3g}", "yes" if rep.passed else "NO"))
    out.append(html_table(["design", "stable inner-gain scales along the path [-]",
                       "RMS deviation [mm]", "max [mm]", "at target [mm]",
                       "peak current / i_max [A]", "validator passed"], rows))
    out.append(f"<pre>{esc(closed.table())}</pre>")
    if closed.gain_margin is not None:
        out.append('<img src="closed_loop_gain_margin.png" '
                   'alt="stable inner-gain scales along the path, per-joint design">')
    if arm is not None and arm_closed is not None:
        out += [f"<pre>{esc(arm_closed.table())}</pre>",
                '<img src="closed_loop_arm_gain_margin.png" '
                'alt="stable inner-gain scales along the path, arm design">',
                "<h3>The arm design's verification</h3>",
                f"<pre>{esc(arm.table())}</pre>",
                '<img src="arm_design.png" alt="arm design against per-joint design">']
    return out


def _trajectory_html(data: ReportData) -> str:
    t = data.trajectory
    if not t:
        return ""
    esc = html.escape
    closed_html = _closed_loop_html(t)
    return "\n".join([
        "<h2>9. Inspection trajectory (section 1.2.2)</h2>",
        "<p>The built-in <code>manhole_inspection</code> scenario (assumed coordinates, "
        "stated in its file): task-priority IK with joint limits, obstacle avoidance on "
        "every link and end-effector tracking (<code>cdhr plan</code>).</p>",
        f"<pre>{esc(t['plan'].table())}</pre>",
        '<img src="plan_scenario.png" alt="scenario">',
        '<img src="plan_strip.png" alt="frame strip">',
        "<h3>Rigid-model plan against the elastic-aware plan (Fig. 1.3)</h3>",
        "<p>Both executed open loop on the full elastic model; the elastic-aware plan is the "
        "optimal control on the elastic model warm-started from the IK (N = "
        f"{10 if data.fast else 40} here; "
        "<code>cdhr plan --optimise</code>).</p>",
        f"<pre>{esc(t['comparison'].table())}</pre>",
        '<img src="elasticity.png" alt="elasticity comparison">', *closed_html])
