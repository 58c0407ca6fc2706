"""Built-in design specs: the two examples of section 4.4, as TOML text.

They are kept as text in a module (rather than ``data/*.toml``) so that a regular
install ships them without a package-data entry; :func:`load_spec` parses them with the
same reader as user files, and ``dumps_spec(load_spec("pendulum"))`` writes an editable
copy.
"""

from __future__ import annotations

__all__ = ["BUILTIN_SPECS"]

_PENDULUM = """\
name = "pendulum"
source = "Ludovico, ch. 4, section 4.4.1, Table 4.1 (inverted pendulum)"
notes = "tau_max = M g l = 147.1 N m; d_off omitted: the offset rule gives 79.62 N m (79.6)"

[torque]            # eq. (4.37): tau_d = tau_max cos(theta)
kind = "pendulum"
mass_kg = 15.0
length_m = 1.0

[motion]
theta_i_rad = 0.5235987755982988    # pi/6
theta_f_rad = 2.6179938779914944    # 5 pi/6

[split]
antagonistic = true
lambda = 0.5
d_off_margin = 0.25

[spring]
stiffness_N_m = 30e3
initial_elongation_m = 0.015

[pulley]
insertion_length_m = 0.25
order = 5
n_grid = 251        # d_alpha = (5 pi/6 - pi/6) / 250 = 8.378e-3 rad
"""

_GENERIC = """\
name = "generic"
source = "Ludovico, ch. 4, section 4.4.2, Table 4.3 (generic torque profile)"
notes = "d_off omitted: the offset rule gives 86.40 N m (86.4)"

[torque]            # eq. (4.43): tau_d = a (cos(theta) - sin(theta)) + c
kind = "generic"
a_Nm = 147.1
c_Nm = 84.4

[motion]
theta_i_rad = 0.5235987755982988    # pi/6
theta_f_rad = 2.6179938779914944    # 5 pi/6

[split]
antagonistic = true
lambda = 0.5
d_off_margin = 0.25

[spring]
stiffness_N_m = 30e3
initial_elongation_m = 0.015

[pulley]
insertion_length_m = 0.25
order = 5
n_grid = 251
"""

#: built-in name -> TOML text
BUILTIN_SPECS: dict[str, str] = {"pendulum": _PENDULUM, "generic": _GENERIC}
