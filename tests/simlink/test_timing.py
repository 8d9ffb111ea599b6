"""LoopTiming: the lateness statistics, against values counted by hand."""

from simlink.timing import LoopTiming


def test_summary_of_five_ticks():
    # GIVEN a 4000 us loop whose iterations started 10, 5, 4000, 20 and 0 us late
    timing = LoopTiming(period_us=4000)
    for late_us in (10.0, 5.0, 4000.0, 20.0, 0.0):
        timing.record(late_us)
    # THEN sorted 0, 5, 10, 20, 4000: p50 = [5 // 2] = 10, p99 = [int(0.99 * 4)] = 20,
    # max 4000, and one overrun (a full period late counts)
    assert timing.summary() == {
        "ticks": 5,
        "overruns": 1,
        "p50_us": 10.0,
        "p99_us": 20.0,
        "max_us": 4000.0,
    }


def test_an_iteration_just_under_a_period_late_is_no_overrun():
    timing = LoopTiming(period_us=1000)
    timing.record(999.9)
    assert timing.overruns == 0 and timing.ticks == 1


def test_an_empty_record_summarises_to_zeros():
    assert LoopTiming(period_us=4000).summary() == {
        "ticks": 0,
        "overruns": 0,
        "p50_us": 0.0,
        "p99_us": 0.0,
        "max_us": 0.0,
    }


def test_duration_quantiles_match_the_sorted_list_below_10_ms():
    # GIVEN 20 000 whole-microsecond durations below 10 ms (a seeded generator)
    import numpy as np

    from simlink.timing import DurationStats

    values = np.random.default_rng(4).integers(0, 10_000, 20_000)
    stats = DurationStats()
    for v in values:
        stats.record(float(v))
    # THEN every quantile is the sorted list's element at int(q (n - 1)), exactly
    ordered = np.sort(values)
    for q in (0.0, 0.1, 0.5, 0.9, 0.99, 1.0):
        assert stats.quantile(q) == float(ordered[int(q * (len(values) - 1))]), q
    assert stats.max_us == float(values.max()) and stats.count == len(values)
    assert abs(stats.summary()["mean_us"] - values.mean()) < 1e-9


def test_long_durations_are_binned_to_one_percent_and_the_max_is_exact():
    import numpy as np

    from simlink.timing import DurationStats

    values = np.random.default_rng(5).uniform(1e4, 5e6, 5000)
    stats = DurationStats()
    for v in values:
        stats.record(float(v))
    ordered = np.sort(values)
    for q in (0.5, 0.99):
        exact = ordered[int(q * (len(values) - 1))]
        assert exact / 1.0101 <= stats.quantile(q) <= exact, q
    assert stats.max_us == float(values.max())


def test_memory_is_fixed_however_many_durations_are_recorded():
    from simlink.timing import DurationStats

    stats = DurationStats()
    sizes = (len(stats.fine), len(stats.coarse))
    for k in range(200_000):
        stats.record(float(k % 50_000))
    stats.record(float("nan"))  # ignored
    stats.record(-3.0)  # counts as 0
    assert (len(stats.fine), len(stats.coarse)) == sizes
    assert stats.count == 200_001
