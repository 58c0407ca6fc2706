"""The entry point of the H-infinity synthesis: both paths run where they apply, the
better verified controller kept (package docstring, "Two paths, and which one is
taken")."""

from __future__ import annotations

import time
from dataclasses import replace

import control
import numpy as np

from ...errors import InputError
from .lmi import check_lmi_options, hinf_lmi
from .result import METHODS, HinfResult, SynthesisError
from .riccati import hinf_riccati

__all__ = ["hinf_syn"]


def hinf_syn(
    plant: control.StateSpace,
    nmeas: int,
    ncon: int,
    *,
    method: str = "auto",
    backoff: float = 1.01,
    bound: float | None = None,
    solver: str = "CLARABEL",
    rtol: float = 1e-4,
    regularisation: tuple[float, ...] = (1e-1, 1e-2, 1e-3),
    lmi_tolerance: float = 0.01,
    verbose: bool = False,
) -> HinfResult:
    """Full-order H-infinity synthesis by the LMI path, the Riccati path, or both.

    ``method="auto"`` runs :func:`hinf_riccati` where the plant is regular (possibly after
    its input-disturbance regularisation) and :func:`hinf_lmi` in every case; the LMI
    controller is taken only when its verified closed-loop norm is within ``lmi_tolerance``
    of (or below) the Riccati one, else the Riccati controller (``method`` of the result
    says which).  The tolerance prefers the LMI controller, computed at the backed-off
    level with bounded Lyapunov variables, where it costs little: the Riccati central
    controller near the optimum is much faster (COMPleib AC4: 4.7e4 against 435 rad/s for
    a level 0.5 % lower).  An SDP
    solver that stalls above the optimum on an ill-conditioned problem (the inner-loop
    plant of chapter 3: 1.22 against 1.10 with Clarabel 0.11) therefore cannot change the
    result, which is then set by SLICOT alone.  Singular plants (``D21 = 0``, rank-deficient
    ``D12``, zeros on the axis) have the LMI path only.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements and of controls.
    method : {"auto", "lmi", "riccati"}, optional
        Solution path.
    backoff, bound, solver
        Of :func:`hinf_lmi`.
    rtol, regularisation
        Of :func:`hinf_riccati`.
    lmi_tolerance : float, optional
        Relative excess of the LMI's verified level over the Riccati one up to which the
        LMI controller is kept, -.
    verbose : bool, optional
        Print the progress.

    Returns
    -------
    HinfResult
        The chosen controller; ``gamma_lmi`` and ``gamma_riccati`` report both paths.

    Raises
    ------
    InputError
        If ``method`` is unknown, an option is out of range, or the plant or the channel
        counts are bad (:func:`~.partition.partition`).
    SynthesisError
        If the requested path(s) fail (with the solver's ``status``).

    Examples
    --------
    >>> import control
    >>> s = control.tf("s")
    >>> P = control.augw(1 / (s + 1) ** 2, (s + 10) / (10 * s + 1), control.tf(0.1, 1))
    >>> res = hinf_syn(P, 1, 1)  # doctest: +SKIP
    >>> res.method, res.status.value, res.solver_status  # doctest: +SKIP
    ('riccati', 'solved', 'optimal')
    """
    if method not in ("auto", *METHODS):
        raise InputError(f"method must be 'auto', 'lmi' or 'riccati', got {method!r}")
    if not (np.isfinite(lmi_tolerance) and lmi_tolerance >= 0):
        raise InputError(f"lmi_tolerance must be a finite number >= 0, got {lmi_tolerance}")
    if method != "riccati":
        check_lmi_options(backoff, bound, solver)
    lmi_kw = {"backoff": backoff, "bound": bound, "solver": solver, "verbose": verbose}
    if method == "lmi":
        return hinf_lmi(plant, nmeas, ncon, **lmi_kw)
    if method == "riccati":
        return hinf_riccati(plant, nmeas, ncon, rtol=rtol, regularisation=regularisation,
                            verbose=verbose)
    t_start = time.perf_counter()
    ric, why = None, ""
    try:
        ric = hinf_riccati(plant, nmeas, ncon, rtol=rtol, regularisation=regularisation,
                           verbose=verbose)
    except SynthesisError as err:       # bad input (InputError) is not caught
        why = f"Riccati path not used: {err}"
    try:
        lmi = hinf_lmi(plant, nmeas, ncon, **lmi_kw)
    except SynthesisError as err:
        if ric is None:
            raise
        return replace(ric, time_s=time.perf_counter() - t_start,
                       detail=f"{ric.detail}; LMI path failed: {err}")
    if ric is None:
        return replace(lmi, time_s=time.perf_counter() - t_start, detail=f"{lmi.detail}; {why}")
    g_ric = ric.gamma_achieved
    if lmi.gamma_achieved <= (1.0 + lmi_tolerance) * g_ric:
        return replace(lmi, gamma_riccati=g_ric, time_s=time.perf_counter() - t_start,
                       detail=(f"LMI closed-loop level {lmi.gamma_achieved:.7g} within "
                               f"{lmi_tolerance:.3g} of the Riccati one {g_ric:.7g}: LMI "
                               f"controller. LMI: {lmi.detail}; {ric.detail}"))
    return replace(ric, gamma_lmi=lmi.gamma_lmi, time_s=time.perf_counter() - t_start,
                   detail=(f"LMI closed-loop level {lmi.gamma_achieved:.7g} ({lmi.solver_status}) "
                           f"more than {lmi_tolerance:.3g} above the Riccati one "
                           f"{g_ric:.7g}: Riccati controller. {ric.detail}; LMI: "
                           f"{lmi.detail}"))

