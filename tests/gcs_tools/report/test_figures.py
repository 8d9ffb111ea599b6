"""The paper's figures: keys, labels and the plotted data, read from the Figure objects."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_tools.report.figures import (
    FIGURE_KEYS,
    FILTERED_LABEL,
    TARGET_LABEL,
    LabelledRun,
    paper_figures,
    save_figures,
    skipped_figures,
)


@pytest.fixture(scope="module")
def runs(series_factory):
    return [
        LabelledRun(series_factory(), "TSMC", "nominal"),
        LabelledRun(series_factory(phase=0.3), "TSMC (1)", "tsmc"),
        LabelledRun(series_factory(phase=0.7), "baseline (2)", "baseline"),
    ]


def _lines(fig):
    (ax,) = fig.axes
    return {line.get_label(): line for line in ax.get_lines()}


def test_all_nine_figures_in_the_papers_order(runs):
    # GIVEN a nominal, a TSMC and a baseline run WHEN the figures are built
    figs = paper_figures(runs)
    # THEN all nine exist, one panel each, with units on both axes and the paper's number
    assert list(figs) == list(FIGURE_KEYS)
    assert FIGURE_KEYS[0] == "fig1_alpha" and FIGURE_KEYS[-1] == "fig9_rudder"
    assert skipped_figures(runs) == {}
    for number, fig in enumerate(figs.values(), start=1):
        (ax,) = fig.axes
        assert ax.get_title().startswith(f"Fig. {number} ")
        assert ax.get_xlabel() == "time (s)"
        assert ax.get_ylabel().endswith("(deg)")
        assert ax.get_legend() is not None


@pytest.mark.parametrize("i, name", [(0, "alpha"), (1, "beta"), (2, "phi")])
def test_response_figures_plot_target_command_and_response_in_degrees(runs, i, name):
    nominal = runs[0].series
    lines = _lines(paper_figures(runs)[f"fig{i + 1}_{name}"])
    assert set(lines) == {TARGET_LABEL, FILTERED_LABEL, "TSMC"}
    for label, rad in (
        (TARGET_LABEL, nominal.target_rad[:, i]),
        (FILTERED_LABEL, nominal.y_c_rad[:, i]),
        ("TSMC", nominal.truth[:, i]),
    ):
        np.testing.assert_array_equal(lines[label].get_xdata(), nominal.time_s)
        np.testing.assert_allclose(lines[label].get_ydata(), np.degrees(rad), rtol=1e-12)


@pytest.mark.parametrize("i, name", [(0, "alpha"), (1, "beta"), (2, "phi")])
def test_error_figures_overlay_both_controllers_e1_in_degrees(runs, i, name):
    lines = _lines(paper_figures(runs)[f"fig{i + 4}_{name}"])
    assert list(lines) == ["TSMC (1)", "baseline (2)"]
    for run in runs[1:]:
        np.testing.assert_array_equal(lines[run.label].get_xdata(), run.series.time_s)
        np.testing.assert_allclose(
            lines[run.label].get_ydata(), np.degrees(run.series.e1_rad[:, i]), rtol=1e-12
        )


@pytest.mark.parametrize("i, name", [(0, "elevator"), (1, "aileron"), (2, "rudder")])
def test_surface_figures_overlay_both_controllers_in_degrees(runs, i, name):
    lines = _lines(paper_figures(runs)[f"fig{i + 7}_{name}"])
    assert list(lines) == ["TSMC (1)", "baseline (2)"]
    for run in runs[1:]:
        np.testing.assert_allclose(
            lines[run.label].get_ydata(), np.degrees(run.series.surface_rad[:, i]), rtol=1e-12
        )


def test_without_a_nominal_run_figs_1_to_3_are_skipped_and_named(runs):
    figs = paper_figures(runs[1:])
    assert list(figs) == list(FIGURE_KEYS[3:])
    assert set(skipped_figures(runs[1:])) == set(FIGURE_KEYS[:3])


def test_with_only_the_nominal_run_figs_4_to_9_are_skipped(runs):
    assert list(paper_figures(runs[:1])) == list(FIGURE_KEYS[:3])
    assert set(skipped_figures(runs[:1])) == set(FIGURE_KEYS[3:])


def test_one_controller_with_uncertainties_still_draws_figs_4_to_9(runs):
    lines = _lines(paper_figures(runs[:2])["fig5_beta"])
    assert list(lines) == ["TSMC (1)"]


def test_save_figures_writes_one_png_per_key(runs, tmp_path):
    figs = paper_figures(runs[1:2])
    written = save_figures({k: figs[k] for k in ("fig4_alpha", "fig7_elevator")}, tmp_path)
    assert sorted(p.name for p in written.values()) == ["fig4_alpha.png", "fig7_elevator.png"]
    for path in written.values():
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
