"""Loop quality counters of the simulated robot (ptc_baxter_sim.loop_stats.LoopStatistics).

Expectations come from the definitions: ticks are classified only once the loop closed (the
first command); the fresh ratio is fresh / classified; the state rate is (N - 1) intervals
over the span of the publish wall times; round-trip percentiles are read from a 10 us
histogram as the upper edge of the bin holding the percentile (so within one bin, 0.01 ms, of
the exact percentile of the same samples); the maximum is exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptc_baxter_sim.loop_stats import RTT_BIN_NS, RTT_BINS, LoopStatistics

BIN_MS = 0.01  # 10 us


def test_histogram_geometry_is_10_us_bins_up_to_100_ms():
    assert RTT_BIN_NS == 10_000
    assert RTT_BIN_NS * RTT_BINS == 100_000_000


# --- fresh / stale -------------------------------------------------------------------------------
def test_fresh_state_is_nan_and_empty():
    stats = LoopStatistics()
    assert not stats.loop_closed
    assert stats.counted_ticks == 0
    assert math.isnan(stats.fresh_ratio)
    assert math.isnan(stats.state_rate_hz)
    assert all(math.isnan(v) for v in stats.round_trip_ms().values())


def test_ticks_before_the_first_command_are_not_counted():
    stats = LoopStatistics()
    for fresh in (True, False, False, True, False):
        stats.tick(fresh)
    assert stats.fresh_ticks == stats.stale_ticks == stats.counted_ticks == 0
    assert math.isnan(stats.fresh_ratio)
    stats.command_received(None)  # closes the loop even without a known round trip
    assert stats.loop_closed
    stats.tick(True)
    stats.tick(False)
    stats.tick(True)
    assert (stats.fresh_ticks, stats.stale_ticks, stats.counted_ticks) == (2, 1, 3)


def test_fresh_ratio_matches_random_classification(rng):
    stats = LoopStatistics()
    stats.command_received(123_456)
    flags = rng.random(5000) < 0.83
    for flag in flags:
        stats.tick(bool(flag))
    assert stats.fresh_ticks == int(flags.sum())
    assert stats.stale_ticks == int((~flags).sum())
    assert stats.fresh_ratio == pytest.approx(flags.mean(), rel=1e-12)
    assert 0.0 <= stats.fresh_ratio <= 1.0


def test_all_stale_is_a_zero_ratio_not_nan():
    stats = LoopStatistics()
    stats.command_received(None)
    for _ in range(10):
        stats.tick(False)
    assert stats.fresh_ratio == 0.0


# --- state rate ----------------------------------------------------------------------------------
def test_state_rate_from_publish_times_1_khz():
    stats = LoopStatistics()
    start = 1_700_000_000_000_000_000  # an absolute wall time, ns
    for k in range(1001):
        stats.state_published(start + k * 1_000_000)
    assert stats.states_published == 1001
    assert stats.state_rate_hz == pytest.approx(1000.0, rel=1e-12)


def test_state_rate_is_intervals_over_span_with_jitter(rng):
    stats = LoopStatistics()
    periods = rng.integers(900_000, 1_100_000, 4999)  # ns, jittered 1 kHz
    times = 5_000 + np.concatenate([[0], np.cumsum(periods)])
    for t in times:
        stats.state_published(int(t))
    expected = (len(times) - 1) / ((times[-1] - times[0]) * 1e-9)
    assert stats.state_rate_hz == pytest.approx(expected, rel=1e-12)
    assert stats.state_rate_hz == pytest.approx(1e9 / periods.mean(), rel=1e-12)


def test_state_rate_needs_two_states_and_a_positive_span():
    stats = LoopStatistics()
    stats.state_published(10)
    assert math.isnan(stats.state_rate_hz)
    stats.state_published(10)
    assert math.isnan(stats.state_rate_hz)  # zero span: no rate, no division by zero
    stats.state_published(10 + 2_000_000)
    assert stats.state_rate_hz == pytest.approx(2 / 2e-3)


def test_state_rate_at_100_hz_starting_at_time_zero():
    stats = LoopStatistics()
    for k in range(101):
        stats.state_published(k * 10_000_000)  # the first publish at wall time 0 counts
    assert stats.state_rate_hz == pytest.approx(100.0, rel=1e-12)


# --- round trips ---------------------------------------------------------------------------------
def _fed(samples_ns) -> LoopStatistics:
    stats = LoopStatistics()
    for sample in samples_ns:
        stats.command_received(int(sample))
    return stats


def _upper_bin_edge_ms(sample_ns: float) -> float:
    return (math.floor(sample_ns / RTT_BIN_NS) + 1) * RTT_BIN_NS * 1e-6


@pytest.mark.parametrize("n", [1, 2, 7, 100, 999, 10_000])
def test_round_trip_percentiles_within_one_bin_of_numpy(rng, n):
    samples = rng.lognormal(mean=math.log(250_000), sigma=0.5, size=n).astype(np.int64)
    stats = _fed(samples)
    rtt = stats.round_trip_ms()
    assert stats.summary(0)["round_trips"] == n
    for key, q in (("p50", 50), ("p99", 99)):
        # The histogram reports the upper edge of the bin that holds the percentile sample
        # (inverted CDF): exact to the bin.
        sample = np.percentile(samples, q, method="inverted_cdf")
        assert rtt[key] == pytest.approx(_upper_bin_edge_ms(sample), abs=1e-12)
        if n >= 100:  # dense samples: numpy's interpolated percentile is in the same bin
            exact_ms = np.percentile(samples, q) * 1e-6
            assert abs(rtt[key] - exact_ms) <= BIN_MS + 1e-12
    assert rtt["max"] == samples.max() * 1e-6  # exact, not binned
    assert rtt["p50"] <= rtt["p99"] <= rtt["max"] + BIN_MS


def test_round_trip_percentile_on_a_bin_edge():
    # 10 samples at exactly 20 us: they belong to bin [20, 30) us, whose upper edge is 30 us.
    stats = _fed([20_000] * 10)
    rtt = stats.round_trip_ms()
    assert rtt["p50"] == pytest.approx(0.03)
    assert rtt["max"] == pytest.approx(0.02)
    # one just below the edge is in [10, 20) us
    assert _fed([19_999]).round_trip_ms()["p50"] == pytest.approx(0.02)


def test_round_trip_p99_sees_the_tail():
    # 990 round trips of 0.2 ms and 10 of 5 ms: p99 is still 0.2 ms (990 / 1000 = 0.99),
    # with one more slow one it is in the 5 ms bin.
    fast, slow = [200_000] * 990, [5_000_000] * 10
    rtt = _fed(fast + slow).round_trip_ms()
    assert rtt["p50"] == pytest.approx(0.21)
    assert rtt["p99"] == pytest.approx(0.21)
    assert rtt["max"] == pytest.approx(5.0)
    rtt = _fed(fast[:-1] + slow + [5_000_000]).round_trip_ms()
    assert rtt["p99"] == pytest.approx(5.01)


def test_round_trips_beyond_the_histogram_go_to_the_last_bin_but_max_is_exact():
    stats = _fed([1_000_000_000, 2_500_000_000])  # 1 s and 2.5 s
    rtt = stats.round_trip_ms()
    assert rtt["p50"] == pytest.approx(100.0)  # the last bin's upper edge: "100 ms or more"
    assert rtt["max"] == pytest.approx(2500.0)


def test_commands_without_round_trip_are_not_samples():
    stats = _fed([300_000, 400_000])
    stats.command_received(None)
    assert stats.summary(0)["round_trips"] == 2
    assert stats.round_trip_ms()["max"] == pytest.approx(0.4)


# --- summary -------------------------------------------------------------------------------------
def test_summary_carries_what_the_demo_reads():
    stats = LoopStatistics()
    for k in range(11):
        stats.state_published(k * 1_000_000)
    stats.command_received(150_000)
    stats.tick(True)
    stats.tick(False)
    stats.tick(True)
    stats.missed_ticks = 4
    stats.rejected_commands = 2
    summary = stats.summary(timeouts=3)
    # keys the robot node puts in its status (ptc_msgs_util.status.RobotLoopStatus)
    expected = {"state_rate_hz", "fresh_command_ratio", "fresh_ticks", "stale_ticks",
                "missed_ticks", "round_trip_ms", "round_trips", "timeouts",
                "rejected_commands", "states_published"}
    assert expected <= set(summary)
    assert summary["state_rate_hz"] == pytest.approx(1000.0)
    assert summary["fresh_command_ratio"] == pytest.approx(2 / 3)
    assert (summary["fresh_ticks"], summary["stale_ticks"]) == (2, 1)
    assert summary["missed_ticks"] == 4
    assert summary["rejected_commands"] == 2
    assert summary["timeouts"] == 3
    assert summary["states_published"] == 11
    assert summary["round_trips"] == 1
    assert set(summary["round_trip_ms"]) == {"p50", "p99", "max"}
    assert summary["round_trip_ms"]["max"] == pytest.approx(0.15)
    assert summary["round_trip_ms"]["p50"] == pytest.approx(0.16)
    # summary() is a snapshot: it resets nothing
    again = stats.summary(timeouts=3)
    assert again["round_trip_ms"] == summary["round_trip_ms"]
    assert {k: v for k, v in again.items() if k != "round_trip_ms"} == \
        {k: v for k, v in summary.items() if k != "round_trip_ms"}


def test_summary_of_an_idle_loop_has_nan_not_errors():
    summary = LoopStatistics().summary(timeouts=0)
    assert math.isnan(summary["state_rate_hz"])
    assert math.isnan(summary["fresh_command_ratio"])
    assert all(math.isnan(v) for v in summary["round_trip_ms"].values())
    assert summary["round_trips"] == summary["states_published"] == 0


def test_a_round_trip_read_below_zero_counts_as_zero_not_as_the_longest():
    """Two threads' clock reads can order an answer's receive stamp before its send time."""
    from ptc_baxter_sim.loop_stats import LoopStatistics

    stats = LoopStatistics()
    for round_trip_ns in (-3_000, 200_000, 300_000):
        stats.command_received(round_trip_ns)
    rtt = stats.round_trip_ms()
    assert rtt["max"] == 0.3 and rtt["p99"] <= 0.31, rtt
