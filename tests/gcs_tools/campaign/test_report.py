"""The report: the pass rate's 95 % Wilson interval, paired differences and worst cases
against hand-computed values."""

import json

import pytest
from scipy.stats import binomtest

from gcs_tools.campaign.report import mcnemar_exact_p, wilson_interval, write_campaign_report


@pytest.mark.parametrize(
    ("only_first", "only_second"), [(6, 0), (0, 6), (3, 9), (10, 10), (1, 0), (0, 0), (25, 7)]
)
def test_mcnemar_exact_p_is_scipys_two_sided_binomial_test_of_the_discordant_pairs(
    only_first, only_second
):
    # GIVEN discordant pair counts THEN the p-value is scipy's exact two-sided binomial
    # test of one count among them at p = 1/2 (1 with none); 6 against 0 is the issue's
    # example, p = 2 / 64 = 0.03125
    n = only_first + only_second
    expected = 1.0 if n == 0 else binomtest(only_first, n, 0.5).pvalue
    assert mcnemar_exact_p(only_first, only_second) == pytest.approx(expected, rel=1e-12)
    if (only_first, only_second) == (6, 0):
        assert mcnemar_exact_p(6, 0) == pytest.approx(0.03125)


def test_wilson_interval_of_8_of_10():
    # By hand, z = 1.96: centre (0.8 + 0.19208) / 1.38416 = 0.71674,
    # half 1.95996 / 1.38416 * sqrt(0.016 + 0.009604) = 0.22658 -> 0.4902 .. 0.9433
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4)
    assert high == pytest.approx(0.9433, abs=1e-4)


def test_wilson_interval_of_all_passed_and_none_passed():
    # n/n: lower bound n / (n + z^2) = 20 / 23.8415 = 0.83887; 0/n mirrors it
    low, high = wilson_interval(20, 20)
    assert low == pytest.approx(20 / (20 + 1.959963984540054**2)) and high == 1.0
    low, high = wilson_interval(0, 20)
    assert low == 0.0 and high == pytest.approx(1 - 20 / (20 + 1.959963984540054**2))


def _campaign_folder(tmp_path, spec_file, flown):
    """A campaign folder of the tiny spec with three samples and made-up metrics."""
    from gcs_tools.campaign import runner
    from gcs_tools.campaign.cli import parameters
    from gcs_tools.campaign.sampling import plan_samples
    from gcs_tools.campaign.spec import load_spec
    from gcs_tools.campaign.store import ResultStore

    spec_file.write_text(spec_file.read_text().replace("n = 2", "n = 3"))
    spec = load_spec(spec_file)
    store = ResultStore(tmp_path, parameters(spec))
    rows = []
    for sample in plan_samples(spec):
        alpha, diverged_s = flown[(sample["controller"], sample["sample_index"])]
        metrics = {
            "e1_rms_deg": {"alpha": alpha, "beta": 0.1, "phi": 0.2},
            "diverged": diverged_s is not None,
            "sim_s": diverged_s or 2.0,
            "wall_s": 0.1,
        }
        raw = {"row": sample["row"], "metrics": metrics, "error": None, "worker": "w"}
        rows.append(runner.build_row(spec, sample, raw, "test"))
    store.add(rows)
    store.finish()
    (tmp_path / "campaign.json").write_text(
        json.dumps({"name": "tiny", "kind": "sample", "version": "test"})
    )
    return tmp_path


def test_paired_differences_outcomes_and_worst_cases_per_controller(tmp_path, spec_file):
    # GIVEN three samples: alpha RMS TSMC 0.5 / 1.0 / 0.8 (all pass), baseline 1.0 (pass),
    # 3.0 diverged at 4 s, 2.5 diverged at 2 s
    flown = {
        ("tsmc", 0): (0.5, None),
        ("tsmc", 1): (1.0, None),
        ("tsmc", 2): (0.8, None),
        ("baseline", 0): (1.0, None),
        ("baseline", 1): (3.0, 4.0),
        ("baseline", 2): (2.5, 2.0),
    }
    folder = _campaign_folder(tmp_path / "c", spec_file, flown)
    # WHEN reported
    summary = write_campaign_report(folder)
    # THEN the paired alpha differences -0.5, -2.0, -1.7 give, by hand: mean -1.4,
    # sd sqrt((0.81 + 0.36 + 0.09) / 2) = 0.793725, the mean's 95 % CI
    # -1.4 -+ 1.959964 x 0.793725 / 1.732051 = -1.4 -+ 0.898168 = -2.298168 .. -0.501832,
    # median -1.7
    paired = summary["paired"]["sample"]
    alpha = paired["e1_rms_deg.alpha"]
    assert alpha["mean_tsmc_minus_baseline"] == pytest.approx(-1.4)
    assert alpha["std"] == pytest.approx(0.793725, abs=1e-6)
    assert alpha["mean_ci95"] == pytest.approx([-2.298168, -0.501832], abs=1e-6)
    assert alpha["median"] == pytest.approx(-1.7)
    assert alpha["tsmc_better_fraction"] == 1.0
    # AND the pass outcomes of the pairs are counted
    assert paired["outcomes"] == {
        "both_pass": 1,
        "tsmc_only": 2,
        "baseline_only": 0,
        "neither": 0,
        "tsmc_diverged": 0,
        "baseline_diverged": 2,
        # two discordant pairs, both the TSMC's: p = 2 x (1/2)^2
        "mcnemar_exact_p": 0.5,
    }
    assert (
        "McNemar's exact test of the 2 discordant pairs: p = 0.5"
        in (folder / "report" / "summary.md").read_text()
    )
    # AND the worst cases are listed per controller: divergences first, the soonest first,
    # then by alpha RMS; each with the commands that fly it again
    order = [(w["controller"], w["status"], w["divergence_s"]) for w in summary["worst"]]
    assert order == [
        ("baseline", "diverged", 2.0),
        ("baseline", "diverged", 4.0),
        ("baseline", "pass", None),
        ("tsmc", "pass", None),
        ("tsmc", "pass", None),
        ("tsmc", "pass", None),
    ]
    assert [w["e1_rms_deg.alpha"] for w in summary["worst"][3:]] == [1.0, 0.8, 0.5]
    first = summary["worst"][0]
    assert first["refly"] == f"f16-sitl offline --from-campaign {folder} --row 5"
    assert first["refly_sitl"] == f"f16-sitl run --from-campaign {folder} --row 5"
    text = (folder / "report" / "summary.md").read_text()
    assert "both pass 1, TSMC only 2, baseline only 0, neither 0" in text
    assert "mean's 95 % CI -2.298 to -0.502" in text
