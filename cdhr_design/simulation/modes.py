"""Modal analysis of a linearised System: natural frequencies, damping, participation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models.system import System


@dataclass(frozen=True, eq=False)
class Mode:
    """One eigenvalue (or conjugate pair) of the linearised model."""

    eigenvalue: complex
    natural_frequency: float     #: |lambda| [rad/s]
    damping: float               #: -Re(lambda) / |lambda| [-]
    dominant_states: tuple[str, ...]  #: states with the largest participation

    @property
    def frequency_hz(self) -> float:
        """Natural frequency [Hz]."""
        return self.natural_frequency / (2 * np.pi)

    @property
    def oscillatory(self) -> bool:
        """True for a complex pair."""
        return abs(self.eigenvalue.imag) > 1e-9 * max(abs(self.eigenvalue), 1e-300)


@dataclass(frozen=True, eq=False)
class ModalAnalysis:
    """Eigen-analysis of f linearised at an operating point."""

    system_name: str
    modes: tuple[Mode, ...]
    x0: np.ndarray

    @property
    def oscillatory_modes(self) -> tuple[Mode, ...]:
        """Complex-pair modes sorted by natural frequency (one entry per pair)."""
        return tuple(m for m in self.modes if m.oscillatory)

    def table(self, only_oscillatory: bool = False) -> str:
        """A printable table of the modes."""
        rows = [f"{'lambda [1/s]':>26s} {'w_n [rad/s]':>12s} {'f [Hz]':>9s} {'zeta':>8s}  "
                "dominant states"]
        for m in (self.oscillatory_modes if only_oscillatory else self.modes):
            lam = f"{m.eigenvalue.real:.4g}{m.eigenvalue.imag:+.4g}j"
            rows.append(f"{lam:>26s} {m.natural_frequency:12.4g} {m.frequency_hz:9.4g} "
                        f"{m.damping:8.4f}  {', '.join(m.dominant_states)}")
        return "\n".join(rows)


def modal_analysis(system: System, x0, u0=None, top: int = 2,
                   zero_tol: float = 1e-9) -> ModalAnalysis:
    """Eigenvalues of the Jacobian of f at (x0, u0), grouped into modes.

    Parameters
    ----------
    system : System
    x0, u0 : operating point (state, input; u0 defaults to zero)
    top : number of dominant states to name per mode (largest |left x right|
        eigenvector products, the participation factors)
    zero_tol : eigenvalues with |lambda| below this [1/s] are reported as rigid/locked
        modes (natural frequency 0)

    Returns
    -------
    ModalAnalysis
    """
    lin = system.linearize(x0, u0)
    a = np.asarray(lin.A)
    lam, right = np.linalg.eig(a)
    left = np.linalg.inv(right).T
    part = np.abs(left * right)
    modes = []
    seen = np.zeros(lam.size, dtype=bool)
    order = np.argsort(np.abs(lam))
    for k in order:
        if seen[k] or lam[k].imag < -1e-12 * max(abs(lam[k]), 1e-300):
            seen[k] = True
            continue
        seen[k] = True
        w = abs(lam[k])
        zeta = -lam[k].real / w if w > zero_tol else 1.0
        idx = np.argsort(part[:, k])[::-1][:top]
        modes.append(Mode(eigenvalue=complex(lam[k]), natural_frequency=float(w),
                          damping=float(zeta),
                          dominant_states=tuple(system.state_names[i] for i in idx)))
    return ModalAnalysis(system_name=system.name, modes=tuple(modes), x0=np.asarray(x0))
