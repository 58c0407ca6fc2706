"""Plotting never chooses matplotlib's backend (a notebook keeps its own); the ``cdhr``
command chooses Agg once, for itself, unless MPLBACKEND names another.

Each check runs in a fresh interpreter: a backend, once chosen, stays for the process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

PLOTTING = sorted(p.stem for p in (Path(__file__).resolve().parents[2] / "cdhr_design"
                                    / "plotting").glob("*.py") if p.stem != "__init__")

_DRAW = r"""
import sys
import numpy as np
import matplotlib
matplotlib.get_backend()                       # resolve the user's choice first
before = matplotlib.get_backend()
import cdhr_design.plotting
for name in {modules!r}:
    __import__(f"cdhr_design.plotting.{{name}}")
assert matplotlib.get_backend() == before, ("import", before, matplotlib.get_backend())

from cdhr_design.identification.result import FitResult
from cdhr_design.plotting import (plot_energy_audit, plot_fit, plot_modes,
                                  plot_simulation, plot_verification)
from cdhr_design.pulley.verify import TorqueVerification
from cdhr_design.simulation.energy import EnergyAudit
from cdhr_design.simulation.modes import ModalAnalysis, Mode
from cdhr_design.simulation.simulate import SimulationResult

out = sys.argv[1]
w = np.linspace(-50.0, 50.0, 9)
tau = 0.05 * np.arctan(0.02 * w)
fit = FitResult(title="synthetic", names=("alpha", "beta"), units=("N m", "s/rad"),
                values=np.array([0.05, 0.02]), std=np.array([1e-3, 1e-3]),
                ci95=np.array([[0.048, 0.052], [0.018, 0.022]]),
                covariance=np.diag([1e-6, 1e-6]), correlation=np.eye(2),
                residuals=np.zeros(9), rss=0.0, dof=7, r_squared=1.0, kind="harmonic",
                data={{"speed": w, "torque": tau, "torque_std": 0 * w + 1e-4,
                      "curve": {{"speed": w, "torque": tau, "half_width": 0 * w + 1e-4}}}})
t = np.linspace(0.0, 1.0, 11)
sim = SimulationResult(system_name="s", t=t, x=t[:, None], u=t[:, None],
                       outputs={{"y": np.column_stack([t, 2 * t])}}, state_names=("x",),
                       input_names=("u",), method="cvodes", rate=10.0, wall_time=0.1,
                       energy=t, supplied_energy=t, dissipated_energy=0 * t)
ver = TorqueVerification(theta=t, desired=t, torque=t[None, :], elongation=t[None, :],
                         moment_arm=t[None, :], failures=())
audit = EnergyAudit(t=t, stored=t, supplied=t, dissipated=0 * t)
modes = ModalAnalysis(system_name="s", x0=np.zeros(2),
                      modes=(Mode(complex(-1.0, 10.0), 10.05, 0.1, ("x",)),))
for k, fig in enumerate([fit.plot(), plot_fit(fit, path=f"{{out}}/fit.png"),
                         sim.plot(f"{{out}}/sim.png"), plot_simulation(sim),
                         ver.plot(f"{{out}}/ver.png"), plot_verification(ver),
                         audit.plot(f"{{out}}/audit.png"), plot_energy_audit(audit),
                         modes.plot(f"{{out}}/modes.png"), plot_modes(modes)]):
    assert fig.axes, k
assert matplotlib.get_backend() == before, ("draw", before, matplotlib.get_backend())
print(matplotlib.get_backend())
"""


def _run(code: str, env_update: dict, *args: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "DISPLAY",
                                                           "WAYLAND_DISPLAY")}
    env.update(env_update)
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.strip().splitlines()[-1]


def test_there_are_plotting_modules_to_check():
    assert len(PLOTTING) >= 11 and "save" in PLOTTING


def test_importing_and_drawing_keep_the_users_backend(tmp_path):
    """A non-Agg backend chosen beforehand (MPLBACKEND=svg) is still the backend after
    every plotting module is imported and each result's figure drawn and saved."""
    code = _DRAW.format(modules=PLOTTING)
    assert _run(code, {"MPLBACKEND": "svg"}, str(tmp_path)) == "svg"
    for name in ("fit", "sim", "ver", "audit", "modes"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_headless_drawing_works_without_any_choice(tmp_path):
    """No MPLBACKEND, no display: matplotlib falls back to Agg by itself."""
    assert _run(_DRAW.format(modules=PLOTTING), {}, str(tmp_path)).lower() == "agg"


_CLI = """
import os
import cdhr_design.cli as cli
assert cli.main(["params", "list"]) == 0
print(os.environ.get("MPLBACKEND"))
"""


def test_the_command_chooses_agg_unless_the_user_did():
    assert _run(_CLI, {}) == "Agg"
    assert _run(_CLI, {"MPLBACKEND": "svg"}) == "svg"
