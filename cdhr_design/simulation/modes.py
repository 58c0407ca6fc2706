"""Modal analysis of a linearised System: natural frequencies, damping, participation."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..models.system import System
from ..results import Result, Status

__all__ = ["ModalAnalysis", "Mode", "modal_analysis"]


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

    def to_dict(self) -> dict[str, Any]:
        """``{eigenvalue_1_s: [re, im], natural_frequency_rad_s, frequency_Hz, damping,
        oscillatory, dominant_states}``."""
        return {"eigenvalue_1_s": [self.eigenvalue.real, self.eigenvalue.imag],
                "natural_frequency_rad_s": self.natural_frequency,
                "frequency_Hz": self.frequency_hz, "damping": self.damping,
                "oscillatory": self.oscillatory, "dominant_states": list(self.dominant_states)}


@dataclass(frozen=True, eq=False)
class ModalAnalysis(Result):
    """Eigen-analysis of f linearised at an operating point.

    Attributes
    ----------
    system_name : str
    modes : tuple of Mode
        One entry per real eigenvalue or conjugate pair, by increasing |lambda|.
    x0 : numpy.ndarray
        The operating point (state, SI).
    """

    system_name: str
    modes: tuple[Mode, ...]
    x0: np.ndarray

    @property
    def status(self) -> Status:
        """``solved``: the eigenvalues were computed (no requirement is attached)."""
        return Status.SOLVED

    @property
    def stable(self) -> bool:
        """Every eigenvalue has a non-positive real part."""
        return all(m.eigenvalue.real <= 0 for m in self.modes)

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

    def to_dict(self) -> dict[str, Any]:
        """``{system, status, x0, modes: [Mode.to_dict()]}``."""
        return {"system": self.system_name, "status": self.status.value, "x0": self.x0,
                "modes": [m.to_dict() for m in self.modes]}

    def plot(self, path: str | Path | None = None) -> Any:
        """Natural frequency against damping ratio of the oscillatory modes (see
        :func:`cdhr_design.plotting.report_figures.plot_modes`)."""
        from ..plotting.report_figures import plot_modes

        return plot_modes(self, path=path)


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
