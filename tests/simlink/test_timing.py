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
