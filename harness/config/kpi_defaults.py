"""Defaults the scenario schema gives its ``[metrics]`` table and the KPIs fall back to.

Defined here, once, with no heavy imports, so that loading a scenario (and
``run-scenario --help``) does not import pandas through :mod:`harness.kpi`; the KPIs
re-export them (:data:`harness.kpi.measures.SETTLE_MIN_S`).
"""
from __future__ import annotations

#: Default of the scenario's ``metrics.settle_min_s``: a run is settled only if it is seen
#: inside the band for at least this long before its end, s. It is longer than the half
#: period of the slowest oscillations that can carry an error back out of the band (the
#: phugoid, Table 9: 0.187 rad/s, 17 s; the 3-D runs' vertical limit cycle) and equal to the
#: time a leg is given to settle (:data:`harness.kpi.measures.STEADY_AFTER_LEG_S`): a run
#: that enters the band in its last seconds has not shown that it stays there.
SETTLE_MIN_S = 20.0
