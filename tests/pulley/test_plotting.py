"""Result objects forward to plotting.pulley (headless: no backend chosen, files
written)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from cdhr_design.errors import InputError


def test_report_and_method_plots(tmp_path, generic_report):
    for kind in ("profiles", "torque", "constraints"):
        fig = generic_report.plot(tmp_path / f"{kind}.png", kind=kind)
        assert (tmp_path / f"{kind}.png").stat().st_size > 5_000
        plt.close(fig)
    fig = generic_report["convex"].plot(tmp_path / "convex.png")
    assert len(fig.axes) == 2                      # one panel per pulley
    plt.close(fig)


def test_verification_plot_and_bad_kind(tmp_path, generic_report):
    fig = generic_report["convex"].verification.plot(tmp_path / "ver.png")
    assert (tmp_path / "ver.png").stat().st_size > 5_000
    assert len(fig.axes) == 2                      # torque and error
    plt.close(fig)
    with pytest.raises(InputError, match="plot kind 'profile'"):
        generic_report.plot(kind="profile")
