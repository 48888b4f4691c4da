"""Integer-tick scheduler: periods, stride, hyper-period and rejected rates."""
import pytest

from harness.sim.scheduler import Scheduler

# Appendix A Table 6/7 rates at the 200 Hz default base rate.
TABLE7 = {"ahrs": 100.0, "gps": 4.0, "altimeter": 10.0, "lateral": 4.0,
          "longitudinal": 10.0, "inner": 50.0, "telemetry": 50.0}


def test_periods_and_stride_at_200_hz():
    s = Scheduler(0.005, TABLE7)
    # 200 Hz / rate: ticks per period
    assert s.periods == {"ahrs": 2, "gps": 50, "altimeter": 20, "lateral": 50,
                         "longitudinal": 20, "inner": 4, "telemetry": 4}
    assert s.stride == 2            # gcd of the periods
    assert s.hyperperiod == 100     # lcm of the periods
    cyc = s.cycle()
    assert len(cyc) == 50
    assert cyc[0] == tuple(TABLE7)  # everything is due at tick 0, in declaration order
    assert cyc[1] == ("ahrs",)      # tick 2
    assert cyc[2] == ("ahrs", "inner", "telemetry")   # tick 4


def test_cycle_matches_due_on_every_tick():
    s = Scheduler(0.005, TABLE7)
    cyc = s.cycle()
    for tick in range(0, 1000):
        due = tuple(n for n in TABLE7 if s.due(n, tick))
        if tick % s.stride:
            assert due == ()
        else:
            assert cyc[(tick % s.hyperperiod) // s.stride] == due


def test_time_is_counted_not_summed():
    s = Scheduler(0.005, TABLE7)
    assert s.t_s(60000) == 300.0     # tick * dt, exact here, no accumulated rounding
    assert s.ticks(300.0) == 60000


@pytest.mark.parametrize("dt, rates, bad", [
    (0.005, {"gps": 3.0}, "gps"),                 # 200 / 3 is not an integer
    (0.005, {"ahrs": 400.0}, "ahrs"),             # faster than the base rate
    (0.007, {"ahrs": 100.0}, "ahrs"),             # 142.857 Hz base
    (0.005, {"inner": 0.0}, "inner"),
])
def test_rate_that_does_not_divide_raises(dt, rates, bad):
    with pytest.raises(ValueError, match=bad):
        Scheduler(dt, rates)


def test_bad_dt_raises():
    with pytest.raises(ValueError, match="dt_s"):
        Scheduler(0.0, TABLE7)
