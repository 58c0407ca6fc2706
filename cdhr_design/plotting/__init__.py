"""Figures. Imported lazily by result objects; matplotlib is loaded only here."""

from .simulation import plot_simulation

__all__ = ["plot_simulation"]
