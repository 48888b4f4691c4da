"""Integer-tick scheduler: which blocks run on which base tick.

Time is counted, not summed: the base step is ``dt_s`` and a block of rate ``f`` Hz runs on
every ``period = (1/dt_s)/f`` ticks, at ``t_s = tick * dt_s``. Every rate must divide the
base rate exactly; a rate that does not raises ``ValueError`` naming the block.

Between events JSBSim is stepped in a tight loop: :attr:`Scheduler.stride` is the greatest
common divisor of all periods, so no block can be due on a tick that is not a multiple of it,
and :meth:`Scheduler.cycle` lists, for each stride of one hyper-period (the least common
multiple of the periods), the blocks due then, in the order they were declared.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

#: Relative slack when checking that a rate divides the base rate (floating-point Hz).
RATE_RTOL = 1e-9
#: Most strides in one cycle (the least common multiple of the periods over their greatest
#: common divisor): the cycle is listed once, so a rate of 1e-9 Hz would list 1e11 of them.
#: 100 000 strides hold e.g. a 0.001 Hz block beside the 100 Hz ones at dt = 5 ms.
MAX_CYCLE_STRIDES = 100_000


def cycle_strides(periods_ticks) -> int:
    """Strides in one cycle of blocks with these periods (base ticks): their least common
    multiple over their greatest common divisor. At most :data:`MAX_CYCLE_STRIDES`."""
    return math.lcm(*periods_ticks) // math.gcd(*periods_ticks)


@dataclass(frozen=True, slots=True)
class Block:
    """One scheduled block: its name, rate (Hz) and period in base ticks."""

    name: str
    rate_hz: float
    period_ticks: int


class Scheduler:
    """Rates of the blocks of one run, in integer ticks of the base step.

    Parameters
    ----------
    dt_s : float
        Base step, s (JSBSim's time step).
    rates_hz : mapping of str to float
        Block name -> rate, Hz, in the order blocks run within one tick.

    Raises
    ------
    ValueError
        If ``dt_s`` is not positive or a rate is not positive or does not divide ``1/dt_s``.
    """

    def __init__(self, dt_s: float, rates_hz: Mapping[str, float]):
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"scheduler: dt_s must be a finite time > 0 s, got {dt_s!r}")
        self.dt_s = float(dt_s)
        self.base_hz = 1.0 / self.dt_s
        blocks = []
        for name, rate in rates_hz.items():
            if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
                raise ValueError(f"scheduler: rate of block {name!r} must be > 0 Hz, got {rate!r}")
            ratio = self.base_hz / rate
            period = round(ratio)
            if period < 1 or abs(ratio - period) > RATE_RTOL * ratio:
                raise ValueError(f"scheduler: rate of block {name!r} ({rate:g} Hz) must divide "
                                 f"the base rate 1/dt_s = {self.base_hz:g} Hz")
            blocks.append(Block(name, float(rate), int(period)))
        if not blocks:
            raise ValueError("scheduler: no blocks given")
        self.blocks: tuple[Block, ...] = tuple(blocks)
        self.periods = {b.name: b.period_ticks for b in blocks}
        self.stride = math.gcd(*(b.period_ticks for b in blocks))
        self.hyperperiod = math.lcm(*(b.period_ticks for b in blocks))
        n = cycle_strides(self.periods.values())
        if n > MAX_CYCLE_STRIDES:
            slow = min(blocks, key=lambda b: b.rate_hz)
            raise ValueError(f"scheduler: rate of block {slow.name!r} ({slow.rate_hz:g} Hz) "
                             f"with the others repeats only every {n} strides of "
                             f"{self.stride * self.dt_s:g} s; expected at most "
                             f"{MAX_CYCLE_STRIDES}")

    def t_s(self, tick: int) -> float:
        """Time of a tick, s (``tick * dt_s``; never accumulated)."""
        return tick * self.dt_s

    def ticks(self, duration_s: float) -> int:
        """Number of base ticks in ``duration_s`` (rounded to the nearest tick)."""
        return int(round(duration_s / self.dt_s))

    def due(self, name: str, tick: int) -> bool:
        """Whether block ``name`` runs on ``tick``."""
        return tick % self.periods[name] == 0

    def cycle(self) -> tuple[tuple[str, ...], ...]:
        """Blocks due on each stride of one hyper-period: ``cycle()[(tick % H) // stride]``."""
        return tuple(tuple(b.name for b in self.blocks if k % b.period_ticks == 0)
                     for k in range(0, self.hyperperiod, self.stride))
