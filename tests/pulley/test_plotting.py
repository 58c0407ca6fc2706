"""Result objects forward to plotting.pulley (Agg backend, files written)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402


def test_report_and_method_plots(tmp_path, generic_report):
    for kind in ("profiles", "torque", "constraints"):
        fig = generic_report.plot(kind, path=tmp_path / f"{kind}.png")
        assert (tmp_path / f"{kind}.png").stat().st_size > 5_000
        plt.close(fig)
    fig = generic_report["convex"].plot(tmp_path / "convex.png")
    assert len(fig.axes) == 2                      # one panel per pulley
    plt.close(fig)
