"""Statistics of trial outcomes: Wilson score intervals, paired tests (exact McNemar on paired
outcomes, exact Wilcoxon signed-rank on paired measurements), quartiles and per-group summaries."""
from __future__ import annotations

import math
import statistics
from dataclasses import astuple, dataclass, field, fields
from typing import Any, Iterable, Mapping, Sequence

from .._core import ParameterError
from ..execution.forces import KINDS, peak_by_kind

__all__ = ["wilson_interval", "mcnemar_exact", "WilcoxonResult", "wilcoxon_signed_rank", "quartiles", "RateSummary", "InsertionSummary", "GroupSummary", "summarize"]


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval (no continuity correction) of a binomial proportion:

        centre = (p + z^2 / 2n) / (1 + z^2 / n),  half = z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n)

    with p = successes / trials and z the two-sided standard-normal quantile of `confidence`.
    Unlike the normal (Wald) interval it stays inside [0, 1] and is not empty at 0 or n successes,
    which matters at 20 trials."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ParameterError(f"wilson_interval: trials must be an int >= 1; got {trials!r}")
    if isinstance(successes, bool) or not isinstance(successes, int) or not 0 <= successes <= trials:
        raise ParameterError(f"wilson_interval: successes must be an int in [0, {trials}]; got {successes!r}")
    if not 0.0 < confidence < 1.0:
        raise ParameterError(f"wilson_interval: confidence must be in (0, 1); got {confidence!r}")
    z = statistics.NormalDist().inv_cdf(0.5 + confidence / 2.0)
    n = float(trials)
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2.0 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    # Exact ends at 0 and n successes (the formula gives them up to rounding).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> tuple[int, int, float]:
    """Exact (binomial) McNemar test of paired outcomes a[i], b[i] (the same seed under two
    conditions): (n_ab = a only, n_ba = b only, two-sided p-value). Under the null hypothesis that
    both conditions succeed equally often, the discordant pairs split as Binomial(n_ab + n_ba, 1/2);
    p = min(1, 2 P[X <= min(n_ab, n_ba)]). Concordant pairs carry no information about the difference."""
    if len(a) != len(b):
        raise ParameterError(f"mcnemar_exact: paired outcomes must have equal lengths; got {len(a)} and {len(b)}")
    n_ab = sum(1 for x, y in zip(a, b) if x and not y)
    n_ba = sum(1 for x, y in zip(a, b) if y and not x)
    n = n_ab + n_ba
    if n == 0:
        return 0, 0, 1.0
    tail = sum(math.comb(n, i) for i in range(min(n_ab, n_ba) + 1)) / 2.0 ** n
    return n_ab, n_ba, min(1.0, 2.0 * tail)


#: Decimals the paired differences are rounded to before ranking (in the unit of the data): grid
#: steps that are equal in decimal (40 - 35 and 45 - 40 mm) tie exactly, not to the last bit.
DIFFERENCE_DECIMALS = 9
#: Up to this many non-zero differences the p-value is exact (the distribution is counted); beyond,
#: the normal approximation (the study's pairs are far fewer).
EXACT_MAX_PAIRS = 200


@dataclass(frozen=True)
class WilcoxonResult:
    """A paired Wilcoxon signed-rank test of x against y (differences d = x - y)."""

    pairs: int  #: pairs compared
    zeros: int  #: pairs with d = 0
    positive: int  #: pairs with d > 0 (x larger)
    negative: int  #: pairs with d < 0
    r_plus: float  #: sum of the ranks of |d| over d > 0 (Pratt: zeros ranked, then dropped)
    r_minus: float  #: the same over d < 0
    statistic: float  #: min(r_plus, r_minus) (SciPy's two-sided statistic)
    p_value: float  #: two-sided; exact (method "exact") or the normal approximation ("normal")
    p_normal: float  #: the normal approximation's two-sided p (tie-corrected, Pratt-adjusted, no continuity correction)
    method: str  #: "exact" or "normal" (how p_value was computed)
    median_difference: float  #: median of d (the unit of the data); NaN for no pairs


def wilcoxon_signed_rank(x: Sequence[float], y: Sequence[float]) -> WilcoxonResult:
    """Two-sided Wilcoxon signed-rank test of paired measurements, zero differences by Pratt's
    method: every |d| is ranked (mid-ranks for ties) with the zeros included, then the zeros' ranks
    are dropped. The p-value is exact, conditional on the observed ranks: under the null hypothesis
    each non-zero difference is positive or negative with probability 1/2 independently, so r_plus
    is the sum of a random subset of the observed ranks; its distribution is counted exactly (all
    2^m subsets, by dynamic programming over the doubled ranks, which are integers), ties and zeros
    included, and p = min(1, 2 min(P[R+ <= r_plus], P[R+ >= r_plus])). Beyond EXACT_MAX_PAIRS
    non-zero differences the normal approximation is used. All differences zero (or none): p = 1.

    SciPy 1.10's `wilcoxon(..., method="exact")` assumes no ties and refuses zeros (it falls back
    to the normal approximation); with no ties and no zeros the two agree. Differences are rounded
    to DIFFERENCE_DECIMALS decimals first."""
    if len(x) != len(y):
        raise ParameterError(f"wilcoxon_signed_rank: paired samples must have equal lengths; got {len(x)} and {len(y)}")
    d = [round(float(a) - float(b), DIFFERENCE_DECIMALS) for a, b in zip(x, y)]
    if any(not math.isfinite(v) for v in d):
        raise ParameterError(f"wilcoxon_signed_rank: the samples must be finite; got differences {d}")
    n = len(d)
    if n == 0:
        return WilcoxonResult(0, 0, 0, 0, 0.0, 0.0, 0.0, 1.0, 1.0, "exact", math.nan)
    ranks = _mid_ranks([abs(v) for v in d])
    r_plus = sum(r for r, v in zip(ranks, d) if v > 0)
    r_minus = sum(r for r, v in zip(ranks, d) if v < 0)
    nonzero = [r for r, v in zip(ranks, d) if v != 0]
    zeros = n - len(nonzero)
    p_normal = _wilcoxon_normal_p(r_plus, ranks, zeros, n)
    if not nonzero:
        p, method = 1.0, "exact"
    elif len(nonzero) <= EXACT_MAX_PAIRS:
        p, method = _wilcoxon_exact_p(r_plus, nonzero), "exact"
    else:
        p, method = p_normal, "normal"
    return WilcoxonResult(pairs=n, zeros=zeros, positive=sum(1 for v in d if v > 0),
                          negative=sum(1 for v in d if v < 0), r_plus=r_plus, r_minus=r_minus,
                          statistic=min(r_plus, r_minus), p_value=p, p_normal=p_normal, method=method,
                          median_difference=statistics.median(d))


def _mid_ranks(values: Sequence[float]) -> list[float]:
    """Ranks 1..n of `values`, ties getting the mean of their ranks."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    start = 0
    while start < len(order):
        end = start
        while end + 1 < len(order) and values[order[end + 1]] == values[order[start]]:
            end += 1
        for position in range(start, end + 1):
            ranks[order[position]] = (start + end) / 2.0 + 1.0
        start = end + 1
    return ranks


def _wilcoxon_exact_p(r_plus: float, ranks: Sequence[float]) -> float:
    """Two-sided exact p of r_plus when each of `ranks` counts towards R+ with probability 1/2."""
    doubled = [int(round(2.0 * r)) for r in ranks]  # mid-ranks are multiples of 1/2
    counts = [1] + [0] * sum(doubled)  # counts[s]: subsets whose doubled ranks sum to s (exact integers)
    total = 0
    for rank in doubled:
        total += rank
        for s in range(total, rank - 1, -1):
            counts[s] += counts[s - rank]
    observed = int(round(2.0 * r_plus))
    below = sum(counts[:observed + 1])
    above = sum(counts[observed:])
    return min(1.0, 2.0 * min(below, above) / 2 ** len(ranks))


def _wilcoxon_normal_p(r_plus: float, ranks: Sequence[float], zeros: int, n: int) -> float:
    """The normal approximation's two-sided p of the statistic min(R+, R-) (SciPy's formula,
    zero_method "pratt", correction=False): mean and variance of the n ranks less those of the zeros
    (Cureton), less the tie correction over the non-zero ranks."""
    nonzero_total = n * (n + 1) / 2.0 - zeros * (zeros + 1) / 2.0
    statistic = min(r_plus, nonzero_total - r_plus)
    mean = n * (n + 1) * 0.25 - zeros * (zeros + 1) * 0.25
    variance = n * (n + 1) * (2 * n + 1) - zeros * (zeros + 1) * (2 * zeros + 1)
    nonzero_ranks = sorted(ranks)[zeros:]  # the zeros have the smallest |d|, so the smallest ranks
    for value in set(nonzero_ranks):
        t = nonzero_ranks.count(value)
        variance -= 0.5 * t * (t * t - 1)
    if variance <= 0.0:
        return 1.0
    z = (statistic - mean) / math.sqrt(variance / 24.0)
    return min(1.0, 2.0 * statistics.NormalDist().cdf(-abs(z)))


def quartiles(values: Sequence[float]) -> tuple[float, float, float]:
    """(first quartile, median, third quartile) of `values`, linearly interpolated between order
    statistics (NumPy's default `percentile` method: position p (n - 1) in the sorted values)."""
    ordered = sorted(float(v) for v in values)
    if not ordered:
        raise ParameterError("quartiles: no values")

    def at(fraction: float) -> float:
        position = fraction * (len(ordered) - 1)
        low = math.floor(position)
        high = min(low + 1, len(ordered) - 1)
        return ordered[low] + (ordered[high] - ordered[low]) * (position - low)

    return at(0.25), at(0.5), at(0.75)


@dataclass(frozen=True)
class RateSummary:
    """A success rate with its 95% Wilson interval."""

    successes: int
    trials: int
    rate: float  #: successes / trials
    low: float  #: lower end of the 95% Wilson interval
    high: float  #: upper end

    @classmethod
    def of(cls, outcomes: Sequence[bool]) -> "RateSummary":
        successes, trials = sum(bool(x) for x in outcomes), len(outcomes)
        low, high = wilson_interval(successes, trials)
        return cls(successes, trials, successes / trials, low, high)

    def __str__(self) -> str:
        return f"{self.successes}/{self.trials} = {self.rate:.0%} [{self.low:.0%}, {self.high:.0%}]"


@dataclass(frozen=True)
class InsertionSummary:
    """How often one constraint was reached during the trials of a group, each insertion on its
    own (`dlomimic.execution.insertions`), over the trials that report it (`constraint_<i>_time_s` present)."""

    constraint: int  #: 1 or 2
    trials: int  #: trials that report when the constraint first held the tube
    inserted: int  #: of those, trials in which it held the tube at some time
    lost: int  #: of those, trials in which it let the tube go again afterwards
    first_time_mean_s: float  #: mean time it first held the tube, over `inserted` [s]; NaN if none
    first_time_std_s: float  #: sample standard deviation (ddof = 1) [s]; NaN for fewer than two

    @classmethod
    def of(cls, constraint: int, results: Sequence[Mapping[str, Any]]) -> "InsertionSummary":
        from ..execution.insertions import insertion_fields

        key = f"constraint_{constraint}"
        # Results cached before the fields existed still carry the events they come from.
        results = [r if f"{key}_time_s" in r or "constraint_events" not in r
                   else dict(r) | insertion_fields(r["constraint_events"]) for r in results]
        known = [r for r in results if f"{key}_time_s" in r]
        times = [float(r[f"{key}_time_s"]) for r in known if r[f"{key}_time_s"] is not None]
        return cls(constraint=constraint, trials=len(known), inserted=len(times),
                   lost=sum(1 for r in known if r.get(f"{key}_lost")),
                   first_time_mean_s=statistics.fmean(times) if times else math.nan,
                   first_time_std_s=statistics.stdev(times) if len(times) > 1 else math.nan)

    @classmethod
    def from_row(cls, constraint: int, row: Mapping[str, str]) -> "InsertionSummary":
        """The insertion columns of a `GroupSummary.row()` CSV row (values as text)."""
        key = f"constraint_{constraint}"
        return cls(constraint=constraint, trials=int(row[f"{key}_reported"]),
                   inserted=int(row[f"{key}_inserted"]), lost=int(row[f"{key}_lost"]),
                   first_time_mean_s=float(row[f"{key}_first_time_mean_s"]),
                   first_time_std_s=float(row[f"{key}_first_time_std_s"]))

    def __eq__(self, other: object) -> bool:
        """Field by field, NaN equal to NaN (a summary read back from its CSV row equals itself)."""
        if not isinstance(other, InsertionSummary):
            return NotImplemented
        return all(a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))
                   for a, b in zip(astuple(self), astuple(other)))


@dataclass(frozen=True)
class GroupSummary:
    """Summary of the trials of one group (a condition, a grid point)."""

    label: str
    trials: int
    seeds: tuple  #: the seeds of the group's trials, sorted
    constraint_1: RateSummary
    constraint_2: RateSummary
    success: RateSummary  #: both constraints
    time_mean_s: float  #: mean execution time [s]
    time_std_s: float  #: sample standard deviation (ddof = 1) [s]; NaN for one trial
    peak_force_mean_n: float  #: mean over trials of the per-trial peak contact force [N]
    peak_force_max_n: float  #: largest peak contact force of the group [N]
    statuses: Mapping[str, int]  #: count of each execution status
    #: constraints 1 and 2, each insertion on its own (empty trials count when not reported)
    insertions: tuple = ()
    #: the largest per-trial peak |f| of each primitive kind, {"G", "S", "M", "I"} -> [N], over the
    #: trials that report it (dlomimic.execution.forces; NaN: none, e.g. trial lines from before)
    peak_force_by_kind_max_n: Mapping[str, float] = field(default_factory=dict)
    #: the internal force f_int of the trial with the largest |f_int| [N] (signed: + pulling apart)
    internal_force_max_n: float = math.nan
    #: safety stops per combined state where they happened ("G_l S_r" -> count)
    safety_stops: Mapping[str, int] = field(default_factory=dict)

    def __eq__(self, other: object) -> bool:
        """Field by field, NaN equal to NaN (a summary read back from its CSV row equals itself)."""
        if not isinstance(other, GroupSummary):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    def __repr__(self) -> str:
        return (f"GroupSummary({self.label}: {self.trials} trials, constraint 1 {self.constraint_1}, "
                f"constraint 2 {self.constraint_2}, both {self.success}, time {self.time_mean_s:.1f} s)")

    def row(self) -> dict[str, Any]:
        """A flat dict (CSV row)."""
        row: dict[str, Any] = {"label": self.label, "trials": self.trials}
        for name in ("constraint_1", "constraint_2", "success"):
            rate: RateSummary = getattr(self, name)
            row |= {f"{name}_successes": rate.successes, f"{name}_rate": rate.rate,
                    f"{name}_ci_low": rate.low, f"{name}_ci_high": rate.high}
        row |= {"time_mean_s": self.time_mean_s, "time_std_s": self.time_std_s,
                "peak_force_mean_n": self.peak_force_mean_n, "peak_force_max_n": self.peak_force_max_n,
                "statuses": ";".join(f"{k}:{v}" for k, v in sorted(self.statuses.items())),
                "seeds": " ".join(map(str, self.seeds))}
        row |= {f"peak_force_{kind}_max_n": self.peak_force_by_kind_max_n.get(kind, math.nan) for kind in KINDS}
        row |= {"internal_force_max_n": self.internal_force_max_n,
                "safety_stops": ";".join(f"{k}:{v}" for k, v in sorted(self.safety_stops.items()))}
        for ins in self.insertions:
            name = f"constraint_{ins.constraint}"
            row |= {f"{name}_reported": ins.trials, f"{name}_inserted": ins.inserted, f"{name}_lost": ins.lost,
                    f"{name}_first_time_mean_s": ins.first_time_mean_s,
                    f"{name}_first_time_std_s": ins.first_time_std_s}
        return row

    @classmethod
    def from_row(cls, row: Mapping[str, str]) -> "GroupSummary":
        """The summary of a CSV row written from `row()` (all values as text); the inverse of row()."""
        try:
            rates = {name: RateSummary(int(row[f"{name}_successes"]), int(row["trials"]),
                                       float(row[f"{name}_rate"]), float(row[f"{name}_ci_low"]),
                                       float(row[f"{name}_ci_high"]))
                     for name in ("constraint_1", "constraint_2", "success")}
            statuses = _counts(row["statuses"])
            return cls(label=row["label"], trials=int(row["trials"]),
                       seeds=tuple(int(v) for v in str(row["seeds"]).split()), **rates,
                       time_mean_s=float(row["time_mean_s"]), time_std_s=float(row["time_std_s"]),
                       peak_force_mean_n=float(row["peak_force_mean_n"]),
                       peak_force_max_n=float(row["peak_force_max_n"]), statuses=statuses,
                       insertions=tuple(InsertionSummary.from_row(c, row) for c in (1, 2)
                                        if f"constraint_{c}_reported" in row),
                       # CSVs without force columns (older tables): NaN / empty
                       peak_force_by_kind_max_n={kind: float(row.get(f"peak_force_{kind}_max_n") or math.nan)
                                                 for kind in KINDS},
                       internal_force_max_n=float(row.get("internal_force_max_n") or math.nan),
                       safety_stops=_counts(row.get("safety_stops") or ""))
        except (KeyError, ValueError) as error:
            raise ParameterError(f"not a summary row ({type(error).__name__}: {error}): {dict(row)}") from None


def _same(a: Any, b: Any) -> bool:
    """a == b with NaN equal to NaN, also inside mappings."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _counts(text: str) -> dict[str, int]:
    """"a:1;b:2" (GroupSummary.row's statuses, safety_stops) as a dict."""
    counts = {}
    for item in filter(None, str(text).split(";")):
        name, _, count = item.rpartition(":")
        counts[name] = int(count)
    return counts


def _largest(values: Sequence[float | None]) -> float:
    known = [float(v) for v in values if v is not None]
    return max(known) if known else math.nan


def summarize(label: str, results: Iterable[Mapping[str, Any]]) -> GroupSummary:
    """Summary of trial results (dicts with constraint_1, constraint_2, time_s, peak_force_n, status
    and seed; `success` defaults to both constraints)."""
    results = list(results)
    if not results:
        raise ParameterError(f"summarize: group {label!r} has no trials")
    for index, result in enumerate(results):
        for name in ("constraint_1", "constraint_2", "time_s", "peak_force_n"):
            if name not in result:
                raise ParameterError(f"summarize: trial {index} of group {label!r} has no {name!r}; "
                                     f"keys: {sorted(result)}")
    times = [float(r["time_s"]) for r in results]
    forces = [float(r["peak_force_n"]) for r in results]
    statuses: dict[str, int] = {}
    for r in results:
        statuses[str(r.get("status", ""))] = statuses.get(str(r.get("status", "")), 0) + 1
    by_kind = [peak_by_kind(r) for r in results]
    internal = [r.get("internal_force_peak") for r in results if r.get("internal_force_peak") is not None]
    safety_stops: dict[str, int] = {}
    for r in results:
        if r.get("safety_stop"):
            state = str(r["safety_stop"]["state"])
            safety_stops[state] = safety_stops.get(state, 0) + 1
    return GroupSummary(
        label=label,
        trials=len(results),
        seeds=tuple(sorted(int(r["seed"]) for r in results if "seed" in r)),
        constraint_1=RateSummary.of([r["constraint_1"] for r in results]),
        constraint_2=RateSummary.of([r["constraint_2"] for r in results]),
        success=RateSummary.of([r.get("success", r["constraint_1"] and r["constraint_2"]) for r in results]),
        time_mean_s=statistics.fmean(times),
        time_std_s=statistics.stdev(times) if len(times) > 1 else math.nan,
        peak_force_mean_n=statistics.fmean(forces),
        peak_force_max_n=max(forces),
        statuses=statuses,
        insertions=tuple(InsertionSummary.of(i, results) for i in (1, 2)),
        peak_force_by_kind_max_n={kind: _largest([k[kind] for k in by_kind]) for kind in KINDS},
        internal_force_max_n=max(internal, key=abs) if internal else math.nan,
        safety_stops=safety_stops,
    )
