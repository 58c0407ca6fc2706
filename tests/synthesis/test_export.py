"""Controller export: Tustin discretisation against python-control, and the C header
compiled and run against python-control's discrete simulation."""

from __future__ import annotations

import json
import shutil
import subprocess

import control
import numpy as np
import pytest

from cdhr_design.synthesis.export import (
    c_header,
    discretise,
    state_space_json,
    write_c_header,
    write_json,
)

# the paper's joint-5 controller, eq. B.11
S = control.tf("s")
GC5 = 880.85 * (S + 1.6) * (S + 0.682) / ((S + 0.144) * (S**2 + 52.55 * S + 1376))


def test_tustin_preserves_dc_gain_and_matches_frequency_response():
    kd = discretise(GC5, 200.0)
    assert kd.dt == pytest.approx(1 / 200)
    assert control.dcgain(kd) == pytest.approx(control.dcgain(GC5), rel=1e-9)
    w = np.array([0.1, 1.0, 10.0])
    cont = control.frequency_response(GC5, w).magnitude.ravel()
    disc = control.frequency_response(kd, w).magnitude.ravel()
    np.testing.assert_allclose(disc, cont, rtol=2e-3)     # well below Nyquist (628 rad/s)
    pre = discretise(GC5, 200.0, prewarp=36.0)
    m36 = control.frequency_response(pre, [36.0]).magnitude.ravel()
    np.testing.assert_allclose(m36, control.frequency_response(GC5, [36.0]).magnitude
                               .ravel(), rtol=1e-9)        # exact at the pre-warp frequency


def test_json_round_trip(tmp_path):
    kd = discretise(GC5, 200.0)
    path = tmp_path / "k.json"
    write_json(path, {"discrete": state_space_json(kd)})
    m = json.loads(path.read_text())["discrete"]
    k2 = control.ss(m["A"], m["B"], m["C"], m["D"], m["dt_s"])
    np.testing.assert_allclose(control.dcgain(k2), control.dcgain(kd), rtol=1e-12)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler on this machine")
def test_c_header_runs_like_python_control(tmp_path):
    kd = control.ss(discretise(GC5, 200.0))
    write_c_header(tmp_path / "ctrl.h", kd)
    n = 50
    y = np.sin(0.3 * np.arange(n)) + 0.5
    src = tmp_path / "main.c"
    src.write_text('#include <stdio.h>\n#include "ctrl.h"\nint main(void){\n'
                   f"  double x[CTRL_NX] = {{0}}; double u[1];\n"
                   f"  const double y[{n}] = {{{', '.join(f'{v:.17g}' for v in y)}}};\n"
                   f"  for (int k = 0; k < {n}; ++k) {{ ctrl_step(x, &y[k], u); "
                   'printf("%.17g\\n", u[0]); }\n  return 0;\n}\n')
    exe = tmp_path / "run"
    subprocess.run(["gcc", "-std=c99", "-O2", "-o", str(exe), str(src)], check=True,
                   cwd=tmp_path)
    out = np.array(subprocess.run([str(exe)], capture_output=True, text=True, check=True)
                   .stdout.split(), dtype=float)
    ref = control.forced_response(kd, T=np.arange(n) * kd.dt, U=y).outputs
    np.testing.assert_allclose(out, np.ravel(ref), rtol=1e-10, atol=1e-10)


def test_c_header_needs_a_discrete_controller():
    with pytest.raises(ValueError, match="discrete"):
        c_header(control.ss(GC5))
