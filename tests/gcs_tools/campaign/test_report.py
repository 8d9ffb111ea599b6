"""The pass rate's 95 % Wilson interval against hand-computed values."""

import pytest

from gcs_tools.campaign.report import wilson_interval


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
