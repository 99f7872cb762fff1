"""Plots of the plant chain run headless (Agg) and write files; they take data objects."""

from __future__ import annotations

import pytest

pytest.importorskip("matplotlib", reason="plots need the optional matplotlib dependency")

from adaptive_hinf.plants import (
    fit_main_rotor_torque,
    fit_tail_rotor_thrust,
    linearization_error,
    paper_identified_yaw_model,
    paper_linear_yaw_model,
    paper_trim,
    small_electric_main_rotor,
    small_electric_tail_rotor,
)
from adaptive_hinf.report.plant_plots import (
    plot_linearization_error,
    plot_quadratic_fit,
    plot_rotor_fits,
)


def test_rotor_fit_plots_write_files(tmp_path):
    torque = fit_main_rotor_torque(small_electric_main_rotor(), n=21)
    thrust = fit_tail_rotor_thrust(small_electric_tail_rotor(), n=21)
    fig2, fig3 = plot_rotor_fits(torque, thrust)
    for fig, name in ((fig2, "fig2.png"), (fig3, "fig3.png")):
        fig.savefig(tmp_path / name, dpi=40)
        assert (tmp_path / name).stat().st_size > 500
    assert len(fig2.axes) == 2  # data + residuals
    again = plot_quadratic_fit(thrust, figure=fig3)
    assert again is fig3 and len(fig3.axes) == 2


def test_linearization_error_plot_writes_file(tmp_path):
    model = paper_identified_yaw_model()
    trim = paper_trim(model)
    study = linearization_error(model, paper_linear_yaw_model(), trim, [1.0, 5.0, 20.0],
                                horizon=5.0, n_times=51)
    fig = plot_linearization_error(study, trim=trim)
    path = tmp_path / "linearization_error.pdf"
    fig.savefig(path)
    assert path.stat().st_size > 500


@pytest.mark.slow  # draws and saves every figure of the plant chain
def test_plant_chain_figures_are_saved(tmp_path):
    from adaptive_hinf.plants import build_plant_chain
    from adaptive_hinf.report.plant_plots import save_plant_figures

    chain = build_plant_chain(excursions=(1.0, 20.0), horizon=5.0)
    paths = save_plant_figures(chain, tmp_path / "figs", dpi=40)
    assert sorted(paths) == ["fig2_main_rotor_torque", "fig3_tail_rotor_thrust",
                             "linearization_error"]
    for path in paths.values():
        assert path.exists() and path.stat().st_size > 500
