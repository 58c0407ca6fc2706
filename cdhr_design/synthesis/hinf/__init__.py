"""Full-order continuous-time output-feedback H-infinity synthesis: LMIs, and Riccati where
the plant allows it.

The generalized plant ``P`` has inputs ``[w; u]`` and outputs ``[z; y]``::

    xdot = A x  + B1 w  + B2 u
    z    = C1 x + D11 w + D12 u
    y    = C2 x + D21 w + D22 u

and the controller ``u = K y`` (positive feedback, the sign convention of python-control's
``hinfsyn``) is of the same order as the plant.  :func:`hinf_lmi` minimises the closed-loop
H-infinity norm ``||T_zw||_inf`` with the bounded-real lemma written as linear matrix
inequalities and solved by Clarabel.  Unlike the Riccati (Glover-Doyle) synthesis it
needs none of the regularity assumptions: ``D12``/``D21`` may be rank deficient, ``D11`` may be
non-zero and the plant may have poles on (or very near) the imaginary axis, provided it is
stabilisable from ``u`` and detectable from ``y``.

Two paths, and which one is taken
---------------------------------
:func:`hinf_syn` (``method="auto"``) is the entry point.  The LMI path (:func:`hinf_lmi`)
works on every stabilisable and detectable plant, but an interior-point SDP solver
stops where its double-precision arithmetic runs out: on ill-conditioned problems (the
inner-loop plant of chapter 3 with the printed weights eqs. (B.5)-(B.10): a plant integrator, a
weight pole at 2.5e-5 rad/s and weight poles at 2e3 rad/s) Clarabel ends ``AlmostSolved``
with a zero step length, at a level that depends on its version (J5: 1.40 with Clarabel
0.9.0, 1.20 with 0.11.1, against the optimum 1.10).  Where the plant meets the Glover-Doyle
assumptions, :func:`hinf_riccati` gives a level that is certified rather than trusted: a
bisection on SLICOT ``SB10FD``'s central controller in which a level counts only if the
closed loop is stable and its norm, computed by SLICOT ``AB13DD``, does not exceed it.  A
plant with an imaginary-axis mode that the disturbances do not reach (A4; the integrator
of eq. (B.4)) is regularised by a small input disturbance, which can only raise every
controller's norm.  The LMI controller is kept when its verified norm is below the
Riccati one or within 1 % of it (``lmi_tolerance``; the LMI controller is better
conditioned), else the Riccati controller; :attr:`HinfResult.method` says which, and
:attr:`HinfResult.status` is a :class:`~cdhr_design.results.Status` and
:attr:`HinfResult.solver_status` one of the constants :data:`STATUSES`.  Singular plants
(``D21 = 0`` in AC2, REA1, DIS2) have the LMI path only.  Every Clarabel setting that
decides the answer is pinned (:data:`CLARABEL_SETTINGS`).

Choice of LMI form
------------------
Both standard forms are used, each where it was found to work better (tried on the five
COMPleib plants of the tests, AC2, AC4, HE5, REA1, DIS2):

* the *optimal level* comes from the Gahinet-Apkarian **elimination** form (variables
  ``R, S`` and ``gamma`` only, projected on the null spaces of ``[B2^T D12^T]`` and
  ``[C2 D21]``).  Near the optimum of singular problems (``D21 = 0`` in AC2, REA1, DIS2; the
  nearly singular AC4 whose Riccati optimal controller has a pole at -4e8 rad/s) the
  controller variables of the change-of-variables form diverge, and Clarabel then stops
  0.2-1 % above the optimum (AC4: 0.5612-0.5645 depending on the bound, against 0.55729
  verified); the elimination SDP has no controller variables and gives 0.55749 (AC4) and
  0.94742 (DIS2, 0.9488-0.9499 by change of variables).  Where Clarabel fails on it (HE5,
  large bounds) the change-of-variables SDP supplies the level instead.
* the *controller* comes from the **change-of-variables** form of Scherer, Gahinet and
  Chilali (1997) / Masubuchi et al. (1998) (variables ``X, Y`` and ``Ahat, Bhat, Chat,
  Dhat``) solved at the backed-off level: it handles ``D11 != 0`` and rank-deficient
  ``D12``/``D21`` without special cases, admits the conditioning constraints directly and
  yields the controller by *linear* equations, whereas the elimination form would need a
  further LMI in the controller matrices with the closed-loop Lyapunov matrix fixed, the
  step that is ill conditioned at the optimum.

Numerical procedure (what the literature recommends for a usable controller)
--------------------------------------------------------------------------
1. *Scaling*: ``D22`` is removed by the loop transformation ``K = K0 (I + D22 K0)^-1``;
   the control and measurement channels are normalised and the state coordinates are
   diagonally balanced (Osborne iteration on ``[[A, B], [C, 0]]`` with power-of-two factors,
   so the scaling itself is exact).
2. *Optimal level*: one SDP minimises ``gamma`` with strict margins (the LMIs are imposed
   ``<= -eps I``, ``eps = 1e-9`` times the largest data entry, since an interior-point
   solver returns points on the boundary) and a bound on ``||R||, ||S||``.  The optimum of
   singular problems (and of problems whose optimal controller is very fast or cancels
   plant poles on the axis) is only approached as these diverge, so the bound is raised
   ``1e2, 1e4, 1e6`` until the level stops improving.  If it does not converge, the search
   is repeated in state coordinates rescaled so that ``diag(R) = diag(S)`` (the same bound
   then reaches much further: a lightly damped mixed-sensitivity example went from 0.871
   to the Riccati optimum 0.510), then in the coordinates where the best ``R`` and ``S`` are
   the same diagonal matrix (the inner-loop plant of chapter 3: 1.168 -> 1.126 against the
   Riccati optimum 1.12 of the regularised plant), and, where the solver fails or the level is still
   falling by more than 1 %, in the unbalanced coordinates.  The status text says
   "bound-limited" when the level was still falling at the largest bound.
3. *Well-conditioned re-solve*: with ``gamma`` fixed at ``backoff * gamma_opt`` the
   change-of-variables LMI is solved with a performance margin of a quarter of the backoff
   (certifying ``||T_zw|| <= (1 + 0.75 (backoff - 1)) gamma_opt``, i.e. 0.75 % above the
   optimum by default), first for the least ``beta`` with ``X, Y <= beta I``, then
   maximising ``t`` in ``[[X, I], [I, Y]] >= t I`` with ``X, Y <= 2 beta I``: bounded,
   well-separated ``X`` and ``Y`` keep ``I - X Y`` well conditioned and the controller
   bandwidth moderate (a factor 10 instead of 2 gave 3.5 times faster controller poles on
   REA1 and DIS2 for about the same level).
4. *Reconstruction*: ``M N^T = I - X Y`` from an SVD ``U S V^T`` with ``M = U S^1/2``,
   ``N = V S^1/2`` (balanced; the inverses are ``S^-1/2 U^T`` etc.), then the linear
   equations for ``A_K, B_K, C_K, D_K``; the controller realisation is balanced.
5. *Verification*: the closed loop is formed from the original (unscaled) plant, its poles
   are checked to be in the open left half plane and ``||T_zw||_inf`` is computed
   independently (python-control ``linfnorm``, i.e. SLICOT ``AB13DD``).  If the
   controller does not stabilise or misses the level, the re-solve is repeated with larger
   backoffs (1.02, 1.05, 1.2) and at the levels found with smaller bounds before a
   :class:`SynthesisError` is raised.

Caveats: the LMIs certify stability but no decay rate; like any H-infinity optimal design
the controller may (nearly) cancel plant poles, leaving closed-loop modes as slow as the
cancelled ones (e.g. a plant integrator cancelled by a controller zero at -2e-6 rad/s):
inspect ``closed_loop_poles``.  The SDP solver works to about 1e-8 relative accuracy, so
problems whose near-optimal Lyapunov matrices span many decades (weights with poles
decades apart, nearly singular cheap-control designs) give a bound-limited level a few
percent above the Riccati optimum and take longer (several seconds at 10 states).

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H-infinity control",
Int. J. Robust Nonlinear Control 4, 1994.  C. Scherer, P. Gahinet and M. Chilali,
"Multiobjective output-feedback control via LMI optimization", IEEE TAC 42(7), 1997.
I. Masubuchi, A. Ohara and N. Suda, "LMI-based controller synthesis: a unified formulation

Modules
-------
:mod:`.partition`
    the generalized plant from its blocks (:func:`partitioned_plant`) and back
    (:func:`partition`), with every input check;
:mod:`.scaling`
    the exact power-of-two scaling of channels and states (step 1);
:mod:`.conic`
    the SDPs in Clarabel's conic form (affine matrix expressions, semidefinite cones;
    cvxpy's conventions, without its canonicalisation, which took two to three times the
    solve on these small problems);
:mod:`.lmi_sdp`
    the SDPs of the LMI path and the pinned Clarabel settings (steps 2, 3);
:mod:`.lmi`
    the LMI synthesis :func:`hinf_lmi` (steps 1-5);
:mod:`.controller`
    reconstruction of the controller, the ``D22`` loop transformation, balancing (step 4);
:mod:`.closed_loop`
    the closed loop and its H-infinity norm computed independently of the solvers
    (step 5);
:mod:`.riccati`
    the certified Riccati path :func:`hinf_riccati` and :func:`riccati_assumptions`;
:mod:`.syn`
    the entry point :func:`hinf_syn`;
:mod:`.result`
    :class:`HinfResult`, :class:`SynthesisError` and the level qualifiers
    (:data:`STATUSES`).

Bad input (shapes, channel counts, options, method names) raises
:class:`~cdhr_design.errors.InputError`; a synthesis that runs and cannot deliver raises
:class:`SynthesisError` (a :class:`~cdhr_design.errors.SolverError`, with the solver's
``status``).
"""

from __future__ import annotations

from .closed_loop import closed_loop, hinf_norm
from .lmi import check_lmi_options, hinf_lmi
from .lmi_sdp import CLARABEL_SETTINGS
from .partition import PlantParts, partition, partitioned_plant, read_plant_npz
from .result import (
    BOUND_LIMITED,
    METHODS,
    OPTIMAL,
    OPTIMAL_INACCURATE,
    STATUSES,
    HinfResult,
    SynthesisError,
    level_status,
)
from .riccati import hinf_riccati, riccati_assumptions
from .syn import hinf_syn

__all__ = ["BOUND_LIMITED", "CLARABEL_SETTINGS", "METHODS", "OPTIMAL", "OPTIMAL_INACCURATE",
           "STATUSES", "HinfResult", "PlantParts", "SynthesisError", "check_lmi_options",
           "closed_loop", "hinf_lmi", "hinf_norm", "hinf_riccati", "hinf_syn", "level_status",
           "partition", "partitioned_plant", "read_plant_npz", "riccati_assumptions"]
