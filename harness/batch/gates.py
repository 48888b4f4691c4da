"""KPI gates: a :class:`Gate` (a bound on one metric of the selected runs) and
:func:`evaluate_gates` (every run that fails one), written to ``gates.json`` by
:func:`harness.batch.run_sweep`."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Gate:
    """A KPI gate: every selected run must satisfy it.

    Attributes
    ----------
    name : str
    metric : str
        A key of ``metrics.json`` (see :mod:`harness.kpi`) or ``status``.
    reason : str
        Why the bound is what it is (required: a gate without a reason is rejected).
    max, min : float or None
        Bounds on the metric (inclusive). A NaN or missing metric fails a bounded gate
        (e.g. a run that never settled has no settle time).
    allowed : tuple of str
        For ``metric = "status"``: the statuses that pass.
    groups, scenarios : tuple of str
        Which runs the gate applies to: group names and scenario names; an empty tuple
        matches all. Both given: a run must match both.
    except_scenarios : tuple of str
        Scenarios the gate never applies to (e.g. a run that exists to show an instability).
    use_abs : bool
        Gate |metric| (for signed metrics).
    allow_status : tuple of str
        Run statuses a bounded gate accepts (default ``("completed",)``): a run that did not
        complete fails every bounded gate, whatever its metric says (a crash before the
        steady window is not a steady band), unless its status is listed here.
    """

    name: str
    metric: str
    reason: str
    max: float | None = None
    min: float | None = None
    allowed: tuple[str, ...] = ()
    groups: tuple[str, ...] = ()
    scenarios: tuple[str, ...] = ()
    use_abs: bool = False
    except_scenarios: tuple[str, ...] = ()
    allow_status: tuple[str, ...] = ("completed",)

    def applies(self, group: str, scenario: str) -> bool:
        """Whether the gate selects a run of this group and scenario."""
        return ((not self.groups or group in self.groups)
                and (not self.scenarios or scenario in self.scenarios)
                and scenario not in self.except_scenarios)

    def bound_text(self) -> str:
        """The gate as a readable inequality."""
        m = f"|{self.metric}|" if self.use_abs else self.metric
        if self.metric == "status":
            return f"status in {list(self.allowed)}"
        parts = []
        if self.min is not None:
            parts.append(f"{self.min:g} <=")
        parts.append(m)
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        parts.append(f"(run {'/'.join(self.allow_status)})")
        return " ".join(parts)

    def check(self, row: Mapping[str, Any]) -> tuple[bool, Any]:
        """(passed, value) for one metrics row."""
        if self.metric == "status":
            v = row.get("status")
            return v in self.allowed, v
        status = row.get("status")
        if status not in self.allow_status:
            return False, f"run {status}"
        v = row.get(self.metric)
        try:
            x = float(v)
        except (TypeError, ValueError):
            return False, v
        if not math.isfinite(x):
            return False, x
        if self.use_abs:
            x = abs(x)
        ok = (self.max is None or x <= self.max) and (self.min is None or x >= self.min)
        return ok, float(v)


@dataclass(frozen=True)
class GateFailure:
    """One run that failed one gate."""

    gate: str
    run_id: str
    scenario: str
    group: str
    metric: str
    value: Any
    bound: str
    reason: str
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def text(self) -> str:
        v = f"{self.value:.4g}" if isinstance(self.value, float) else repr(self.value)
        ov = ", ".join(f"{k}={x!r}" for k, x in self.overrides.items())
        return (f"GATE FAILED {self.gate}: run {self.run_id} ({self.scenario}"
                + (f"; {ov}" if ov else "") + f"): {self.metric} = {v}, gate {self.bound}"
                f" -- {self.reason}")


def evaluate_gates(table, gates: Sequence[Gate], override_keys: Sequence[str] = ()
                   ) -> list[GateFailure]:
    """Every (gate, run) pair that fails, in gate order then run order.

    ``table`` is the metrics DataFrame (or a sequence of row mappings).
    """
    rows = table.to_dict("records") if hasattr(table, "to_dict") else list(table)
    out = []
    for g in gates:
        for r in rows:
            if not g.applies(r["group"], Path(r["scenario"]).stem):
                continue
            ok, v = g.check(r)
            if not ok:
                ov = {k: r[k] for k in override_keys if k in r and _present(r[k])}
                out.append(GateFailure(g.name, r["run_id"], r["scenario"], r["group"],
                                       g.metric, v, g.bound_text(), g.reason, ov))
    return out


def _present(v: Any) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))
