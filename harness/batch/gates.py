"""KPI gates: a :class:`Gate` (a bound on one metric of the selected runs) and
:func:`evaluate_gates` (every run that fails one), written to ``gates.json`` by
:func:`harness.batch.run_sweep`.

A *probabilistic* gate (``probability`` or ``quantile`` with a ``confidence``) is a verdict on
the selected runs together, not on each: :func:`evaluate_probabilistic` gives one
:class:`GateVerdict` per such gate and set of independent draws, with the estimate, its
one-sided confidence bound (:mod:`.stats`: Clopper-Pearson for a probability, the order
statistic for a quantile), the sample size and pass/fail. A run whose status the gate does
not accept (``allow_status``; by default, one that did not complete) counts against the gate:
the event fails (probability), its value is the worst possible (quantile). Runs ``not run``
(a stopped sweep) are left out.
"""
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
    probability: float | None = None
    quantile: float | None = None
    confidence: float | None = None
    variants: tuple[str, ...] = ()

    @property
    def probabilistic(self) -> bool:
        """A verdict on the selected runs together (``probability`` or ``quantile``)."""
        return self.probability is not None or self.quantile is not None

    def applies(self, group: str, scenario: str, variant: str | None = None) -> bool:
        """Whether the gate selects a run of this group, scenario (and variant)."""
        return ((not self.groups or group in self.groups)
                and (not self.scenarios or scenario in self.scenarios)
                and scenario not in self.except_scenarios
                and (not self.variants or variant in self.variants))

    def bound_text(self) -> str:
        """The gate as a readable inequality."""
        m = f"|{self.metric}|" if self.use_abs else self.metric
        c = f" at {100 * self.confidence:g} % confidence" if self.confidence else ""
        if self.probability is not None:
            ev = (f"status in {list(self.allowed)}" if self.metric == "status"
                  else self._event_text(m))
            return f"P({ev}) >= {self.probability:g}{c}"
        if self.quantile is not None:
            side = f"<= {self.max:g}" if self.max is not None else f">= {self.min:g}"
            return f"p{100 * self.quantile:g}({m}) {side}{c}"
        if self.metric == "status":
            return f"status in {list(self.allowed)}"
        return self._event_text(m)

    def _event_text(self, m: str) -> str:
        parts = []
        if self.min is not None:
            parts.append(f"{self.min:g} <=")
        parts.append(m)
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        parts.append(f"(of a run that {' or '.join(self.allow_status)})")
        return " ".join(parts)

    def check(self, row: Mapping[str, Any]) -> tuple[bool, Any]:
        """(passed, value) for one metrics row."""
        if self.metric == "status":
            v = row.get("status")
            return v in self.allowed, v
        status = row.get("status")
        if status not in self.allow_status:
            return False, RunStatus(str(status))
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


class RunStatus(str):
    """A gate's value when the run's status is not one the gate accepts (``allow_status``):
    the status itself (``"error"``, ``"terminated"``, ...), never a metric's value."""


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
    #: Why the metric has no value, from the run's ``metrics_notes`` ("" when it has one).
    note: str = ""

    def text(self) -> str:
        ov = ", ".join(f"{k}={x!r}" for k, x in self.overrides.items())
        why = f" ({self.note})" if self.note else ""
        if isinstance(self.value, RunStatus):    # the run never gave the KPI a flight to judge
            got = f"no {self.metric}: the run ended '{self.value}'"
        else:
            v = f"{self.value:.4g}" if isinstance(self.value, float) else repr(self.value)
            got = f"{self.metric} = {v}"
        return (f"GATE FAILED {self.gate}: run {self.run_id} ({self.scenario}"
                + (f"; {ov}" if ov else "") + f"): {got}{why}, gate "
                f"{self.bound} -- {self.reason}")


def evaluate_gates(table, gates: Sequence[Gate], override_keys: Sequence[str] = ()
                   ) -> list[GateFailure]:
    """Every (gate, run) pair that fails, in gate order then run order.

    ``table`` is the metrics DataFrame (or a sequence of row mappings).
    """
    rows = table.to_dict("records") if hasattr(table, "to_dict") else list(table)
    out = []
    for g in gates:
        if g.probabilistic:          # a verdict on all runs: evaluate_probabilistic
            continue
        # a KPI no run has a value of: it does not apply to these runs (its `when`), and
        # every run failed the gate with '= None' and no word of why
        nowhere = g.metric != "status" and not any(_present(r.get(g.metric)) for r in rows)
        for r in rows:
            if r.get("status") == "not run":     # a stopped sweep: nothing to judge
                continue
            if not g.applies(r["group"], Path(r["scenario"]).stem, _variant(r)):
                continue
            ok, v = g.check(r)
            if not ok:
                ov = {k: r[k] for k in override_keys if k in r and _present(r[k])}
                note = "" if _present(v) or isinstance(v, str) else (
                    metric_note(r.get("metrics_notes"), g.metric)
                    or ("no run of the sweep has this KPI: it does not apply to these "
                        "runs (see harness.kpi.describe())" if nowhere
                        else "no value, and no reason recorded"))
                out.append(GateFailure(g.name, r["run_id"], r["scenario"], r["group"],
                                       g.metric, v, g.bound_text(), g.reason, ov, note))
    return out


def metric_note(notes: Any, metric: str) -> str:
    """The reason ``metrics_notes`` gives for ``metric`` ("" if none): the notes are
    ``"name: reason; name: reason"`` (:func:`harness.kpi.compute_metrics`)."""
    from harness.kpi.registry import split_notes
    return split_notes(notes).get(metric, "")


def _present(v: Any) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def _variant(r: Mapping[str, Any]) -> str | None:
    v = r.get("variant")
    return v if isinstance(v, str) else None


@dataclass(frozen=True)
class GateVerdict:
    """The verdict of one probabilistic gate over its runs.

    Attributes
    ----------
    gate, metric, bound_text, reason : str
        The gate, its metric, its readable form (:meth:`Gate.bound_text`) and why.
    kind : {"probability", "quantile"}
    n : int
        Runs the gate selected (a stopped sweep's ``not run`` left out).
    k : int
        Probability: runs where the event held. Quantile: 1-based rank of the order
        statistic that is the bound (0 when n is too small for the confidence asked).
    estimate : float
        k / n, or the sample quantile (the order statistic ceil(q n)).
    bound : float
        One-sided bound at ``confidence``: the Clopper-Pearson lower bound of the
        probability, or the order-statistic upper (``max``) / lower (``min``) bound of the
        quantile (+-inf when n is too small).
    required : float
        The probability asked for, or the quantile gate's ``max`` / ``min``.
    confidence : float
    passed : bool
    """

    gate: str
    metric: str
    kind: str
    n: int
    k: int
    estimate: float
    bound: float
    required: float
    confidence: float
    passed: bool
    bound_text: str
    reason: str
    upper: bool = True
    subset: str = ""

    @property
    def label(self) -> str:
        """The gate's name, and which of its independent sets of draws this verdict is
        (``completes [variant l1]``) when it is judged on more than one."""
        return f"{self.gate} [{self.subset}]" if self.subset else self.gate

    def text(self) -> str:
        """One line: gate, estimate, bound, sample size and verdict."""
        head = f"GATE {'PASS' if self.passed else 'FAIL'} {self.label}: {self.bound_text}: "
        c = f"{100 * self.confidence:g} %"
        if self.n == 0:
            return head + "no runs selected, n = 0"
        if self.kind == "probability":
            return (head + f"estimate {self.estimate:.4f} ({self.k}/{self.n}), "
                    f"lower {c} bound {self.bound:.4f} "
                    f"{'>=' if self.passed else '<'} {self.required:g}, n = {self.n}")
        rank = (f"order statistic {self.k} of {self.n}" if self.k else
                f"n = {self.n} too small for this confidence")
        if self.upper:
            ok = "<=" if self.passed else ">"
        else:
            ok = ">=" if self.passed else "<"
        return (head + f"estimate {self.estimate:.4g}, {'upper' if self.upper else 'lower'} "
                f"{c} bound {self.bound:.4g} ({rank}) {ok} {self.required:g}, n = {self.n}")

    def to_json(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("estimate", "bound"):       # JSON has no inf/NaN: null, with the text
            if not math.isfinite(d[k]):
                d[k] = None
        d["text"] = self.text()
        return d


def _draw(r: Mapping[str, Any]) -> int | None:
    """A row's Monte Carlo draw index; None outside Monte Carlo blocks (the table writes -1
    there when the sweep has any block, and has no ``draw`` column when it has none)."""
    d = r.get("draw")
    try:
        i = None if d is None or d != d else int(d)
    except (TypeError, ValueError):
        return None
    return i if i is not None and i >= 0 else None


def independent_sets(sel: Sequence[Mapping[str, Any]]) -> list[tuple[str, list]]:
    """``sel`` split into sets of independent draws, each with its label ('' for one set).

    The runs of one Monte Carlo block share their draws: every variant and every scenario of
    the block flies draw i with the same values and the same run seed. A gate over several of
    them counted each draw once per variant and scenario as if they were independent trials
    (the bounds' assumption), and could pass more often than its confidence allows: one law
    at 249/250 (bound 0.9845, a FAIL at 0.99) passed pooled with another's 250/250. So the
    runs with a draw index are split by (block, variant, scenario) when more than one such
    set is selected; runs without one (grid runs) stay one set.
    """
    keyed: dict[tuple, list] = {}
    plain: list = []
    for r in sel:
        if _draw(r) is None:
            plain.append(r)
        else:
            keyed.setdefault((r.get("group"), _variant(r), Path(r["scenario"]).stem),
                             []).append(r)
    if len(keyed) <= 1 and not (keyed and plain):
        return [("", list(sel))]
    names = ("block", "variant", "scenario")
    vary = [i for i in range(len(names)) if len({k[i] for k in keyed}) > 1]
    out = [(", ".join(f"{names[i]} {k[i]}" for i in vary) or "draws", rows)
           for k, rows in keyed.items()]
    if plain:
        out.append(("runs without draws", plain))
    return out


def evaluate_probabilistic(table, gates: Sequence[Gate]) -> list[GateVerdict]:
    """One :class:`GateVerdict` per probabilistic gate and set of independent draws
    (:func:`independent_sets`), in gate order.

    ``P(event) >= p at confidence c`` passes when the Clopper-Pearson lower bound of k / n
    is >= p; ``p<q>(metric) <= max at confidence c`` when the order-statistic upper bound of
    the q-quantile is <= max (``min``: the lower bound >= min). A run whose status the gate
    does not accept (``allow_status``, by default one that did not complete) fails the event /
    takes the worst value; ``not run`` rows are left out. A gate selecting
    the runs of two variants (or scenarios) of one Monte Carlo block is judged on each: every
    one must pass.
    """
    rows = table.to_dict("records") if hasattr(table, "to_dict") else list(table)
    out = []
    for g in gates:
        if not g.probabilistic:
            continue
        sel = [r for r in rows if r.get("status") != "not run"
               and g.applies(r["group"], Path(r["scenario"]).stem, _variant(r))]
        for subset, part in independent_sets(sel):
            out.append(_verdict(g, part, subset))
    return out


def _verdict(g: Gate, sel: Sequence[Mapping[str, Any]], subset: str) -> GateVerdict:
    """The verdict of probabilistic gate ``g`` on the independent runs ``sel``."""
    from . import stats
    n, c = len(sel), float(g.confidence)
    if g.probability is not None:
        # g.check holds the run's status to the gate's allow_status (default: completed),
        # as the printed bound says ("of a run that completed or terminated"); this counted
        # only completed runs whatever allow_status said
        k = sum(1 for r in sel if g.check(r)[0])
        est = k / n if n else math.nan
        lo = stats.clopper_pearson_lower(k, n, c) if n else 0.0
        return GateVerdict(g.name, g.metric, "probability", n, k, est, lo,
                           g.probability, c, bool(n) and lo >= g.probability,
                           g.bound_text(), g.reason, subset=subset)
    upper = g.max is not None
    worst = math.inf if upper else -math.inf
    req = g.max if upper else g.min
    vals = []
    for r in sel:
        try:
            x = float(r.get(g.metric))
        except (TypeError, ValueError):
            x = math.nan
        if (g.metric != "status" and r.get("status") not in g.allow_status) \
                or not math.isfinite(x):
            x = worst
        vals.append(abs(x) if g.use_abs and math.isfinite(x) else x)
    if not n:
        return GateVerdict(g.name, g.metric, "quantile", 0, 0, math.nan, worst, req,
                           c, False, g.bound_text(), g.reason, upper, subset)
    q = float(g.quantile)
    est = stats.sample_quantile(vals, q, nan_as=worst)
    if upper:
        rank = stats.quantile_rank_upper(n, q, c)
        b = stats.quantile_upper_bound(vals, q, c)
        ok = b <= req
    else:
        rank = stats.quantile_rank_lower(n, q, c)
        b = stats.quantile_lower_bound(vals, q, c)
        ok = b >= req
    return GateVerdict(g.name, g.metric, "quantile", n, rank or 0, est, b, req, c,
                       bool(ok), g.bound_text(), g.reason, upper, subset)
