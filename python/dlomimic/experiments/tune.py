"""Gain tuning with Optuna (docs/experiments.md, "Tuning the gains"): the admittance and time-warp
gains that insert both constraints most often at a large base error, searched on training units and
judged on held-out ones (`judge_heldout`).

- **Search space** (`SPACE`; log-uniform factors of Table I's normal row, the paper's time warp):
  p_m, p_d, p_k in x0.25 .. x4, p_tau in 2.5 .. 40 1/m (paper 10), and their bounds: k_min in
  0.05 .. 0.5 of k and d_min in 0.25 .. 1 of d (defaults 0.1 and 0.5), delta_tau_min in
  0.05 .. 0.5 samples per cycle (paper 0.2). Every execution registers its references (the
  robustness study's finding: without it no gain helps across the walls), like the hand-picked
  setting it is compared with.
- **Objective** (maximised): over the training units (seeds 0..9 x the base moved 30 mm towards and
  away from the testbed, "x+" / "x-"), the fraction that inserts both constraints minus
  `FORCE_PENALTY` x the mean peak contact force / 100 N (a 100 N mean peak costs 0.1, two of 20
  units).
- **Pruning**: the units run in chunks (one per worker); after each chunk the running value is
  reported and Optuna's median pruner (`MedianPruner(n_startup_trials=4, n_warmup_steps=4)`) may stop
  the trial. The whole search stops at `max_executions` unit executions (default 300): a trial that
  would pass it is pruned where it is.
- **Storage**: an Optuna study in SQLite (`OUT/study.db`, resumable: a second run continues it) and
  every execution in `OUT/trials.jsonl` (the experiments' cache: an interrupted trial's finished
  units are not executed again). Ctrl-C (`TrialsInterrupted`) keeps every finished trial; a trial
  a killed process left RUNNING is marked FAIL when the next call opens the study.
  `export_study` writes study.json: every trial's parameters, value, state, reports and executions.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .._core import AdmittanceParams, ParameterError, TimeWarp
from .cache import TrialCache
from .executors import TrialProgress, run_trials
from .failures import succeeded
from .stats import RateSummary, mcnemar_exact
from ..execution.options import ControlOptions
from ..execution.perturbation import PerturbationModel
from .trials import TrialFunction, TrialOptions, TrialSpec, demo_digest, run_execution_trial

__all__ = ["SPACE", "FORCE_PENALTY", "TRAINING_SEEDS", "HELDOUT_SEEDS", "BASE_ERROR", "DIRECTIONS", "unit_specs",
           "run_tuning", "export_study", "load_study", "best_trial", "tuned_control", "heldout_specs",
           "heldout_outcomes", "format_heldout", "judge_heldout"]

log = logging.getLogger(__name__)

#: The base error of the tuning's units [m]: the tolerance study's hardest point that the best
#: hand-picked setting still mostly inserts.
BASE_ERROR = 0.03
#: Across the walls, towards and away from the testbed.
DIRECTIONS = ("x+", "x-")
TRAINING_SEEDS = tuple(range(0, 10))
HELDOUT_SEEDS = tuple(range(10, 30))
#: Weight of the mean peak force (per 100 N) against the success rate in the objective.
FORCE_PENALTY = 0.1
#: name -> (low, high) of the log-uniform factor, and what it multiplies (see the module).
SPACE = {"p_m": (0.25, 4.0), "p_d": (0.25, 4.0), "p_k": (0.25, 4.0), "p_tau": (0.25, 4.0),
         "k_min": (0.05, 0.5), "d_min": (0.25, 1.0), "delta_tau_min": (0.25, 2.5)}
#: The hand-picked setting of the robustness study: registered, p_tau x2.
HAND_PICKED = {"time_warp": {"p_tau": 20.0}}


def _absolute(factors: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """The TrialSpec overrides of a point of SPACE: absolute values, 4 significant digits (keys)."""
    normal, warp = AdmittanceParams.paper("normal"), TimeWarp()
    bases = {"p_m": normal.p_m, "p_d": normal.p_d, "p_k": normal.p_k, "k_min": normal.k, "d_min": normal.d,
             "p_tau": warp.p_tau, "delta_tau_min": warp.delta_tau_min}
    values = {name: float(f"{factors[name] * bases[name]:.4g}") for name in factors}
    return {"params": {n: v for n, v in values.items() if n not in ("p_tau", "delta_tau_min")},
            "time_warp": {n: v for n, v in values.items() if n in ("p_tau", "delta_tau_min")}}


def unit_specs(demo: str | Path, demo_sha256: str, seeds: Sequence[int], condition: str = "normal",
               overrides: Mapping[str, Mapping[str, float]] | None = None) -> list[TrialSpec]:
    """The registered trials of `condition` with `overrides` (ControlOptions' params / time_warp, by
    name) on the units seeds x DIRECTIONS at BASE_ERROR, seed-major."""
    control = ControlOptions(**_registered(overrides))
    return [TrialSpec(demo=str(demo), condition=condition, seed=seed, demo_sha256=demo_sha256,
                      options=TrialOptions(perturbation=PerturbationModel(base_error=BASE_ERROR, direction=direction),
                                           control=control))
            for seed in seeds for direction in DIRECTIONS]


def _value(results: Sequence[Mapping[str, Any]]) -> float:
    rate = sum(succeeded(r) for r in results) / len(results)
    peak = sum(float(r.get("peak_force_n") or 0.0) for r in results) / len(results)
    return rate - FORCE_PENALTY * peak / 100.0


def run_tuning(demo: str | Path, out: str | Path, *, budget: int = 40, max_executions: int = 300, workers: int = 1,
               scheduler: str | None = None, seed: int = 0, trial_function: TrialFunction = run_execution_trial,
               on_trial: Callable[[Any, Any], None] | None = None, demo_sha256: str | None = None):
    """Run (or continue) the search for `budget` more Optuna trials (at most `max_executions` unit
    executions in the whole study); returns the optuna Study. `seed` seeds the TPE sampler;
    `on_trial(study, frozen_trial)` is called after each trial (e.g. a progress bar). study.json is
    written at the end, also after Ctrl-C (which then propagates)."""
    import optuna

    for name, value in (("budget", budget), ("max_executions", max_executions), ("workers", workers)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParameterError(f"{name} must be an int >= 1; got {value!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    cache = TrialCache(out / "trials.jsonl")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name="gains", storage=f"sqlite:///{out / 'study.db'}", load_if_exists=True,
                                direction="maximize", sampler=optuna.samplers.TPESampler(seed=seed),
                                pruner=optuna.pruners.MedianPruner(n_startup_trials=4, n_warmup_steps=4))
    if study.user_attrs.get("demo_sha256", sha) != sha:
        raise ParameterError(f"{out / 'study.db'} is a study of another demonstration; use another --out")
    study.set_user_attr("demo_sha256", sha)
    _fail_stale_trials(study)
    chunk = max(workers, 2)

    def executed() -> int:
        return sum(int(t.user_attrs.get("executions", 0)) for t in study.get_trials(deepcopy=False))

    def objective(trial) -> float:
        factors = {name: trial.suggest_float(name, low, high, log=True) for name, (low, high) in SPACE.items()}
        specs = unit_specs(demo, sha, TRAINING_SEEDS, overrides=_absolute(factors))
        results: list[Mapping[str, Any]] = []
        for start in range(0, len(specs), chunk):
            batch = specs[start:start + chunk]
            missing = sum(spec.key not in cache for spec in batch)
            if executed() + missing > max_executions:
                trial.set_user_attr("stopped", "execution budget")
                raise optuna.TrialPruned()
            records = run_trials(batch, trial_function, cache=cache, workers=workers, scheduler=scheduler)
            trial.set_user_attr("executions", int(trial.user_attrs.get("executions", 0)) + missing)
            results += [record["result"] for record in records]
            trial.report(_value(results), step=len(results))
            if trial.should_prune():
                raise optuna.TrialPruned()
        trial.set_user_attr("successes", sum(succeeded(r) for r in results))
        return _value(results)

    def stop_at_budget(study, _trial) -> None:
        if executed() >= max_executions:
            study.stop()

    log.info("tuning: %d trials so far, %d executions", len(study.trials), executed())
    try:
        if executed() < max_executions:
            study.optimize(objective, n_trials=budget, callbacks=[stop_at_budget] + ([on_trial] if on_trial else []),
                           catch=())
    finally:
        export_study(study, out / "study.json")
    return study


def _fail_stale_trials(study) -> None:
    """Trials left RUNNING by an earlier process that was killed (a session's end, SIGKILL; Ctrl-C
    ends its trial itself) are marked FAIL: only one process drives a study (the trial cache's
    lock), so none of them will ever finish. Their executed units stay counted and in the cache."""
    import optuna

    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        log.warning("tuning: trial %d was left running by a killed process (%s units executed); marked FAIL",
                    trial.number, trial.user_attrs.get("executions", 0))
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)


def export_study(study, path: str | Path) -> dict:
    """study.json: every trial's number, state, factors, absolute overrides, value, intermediate
    values and executions; the best trial's number."""
    import optuna

    trials = [{"number": t.number, "state": t.state.name, "factors": t.params,
               "overrides": _absolute(t.params) if set(t.params) == set(SPACE) else None, "value": t.value,
               "intermediate": {str(k): v for k, v in sorted(t.intermediate_values.items())},
               "executions": t.user_attrs.get("executions", 0), "successes": t.user_attrs.get("successes")}
              for t in study.get_trials(deepcopy=False)]
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]
    data = {"study": study.study_name, "direction": "maximize", "space": SPACE, "force_penalty": FORCE_PENALTY,
            "base_error": BASE_ERROR, "training_seeds": list(TRAINING_SEEDS), "demo_sha256": study.user_attrs.get("demo_sha256"),
            "best_trial": study.best_trial.number if complete else None, "trials": trials}
    Path(path).write_text(json.dumps(data, indent=1, allow_nan=False, default=lambda v: None) + "\n")
    return data


def load_study(study_json: str | Path):
    """The study of `study_json` as an in-memory optuna Study (for `optuna.visualization`): every
    finished trial (complete, pruned or failed) with its factors, value, intermediate values and
    executions; a trial still running when the file was written is left out."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    data = json.loads(Path(study_json).read_text())
    space = {name: optuna.distributions.FloatDistribution(low, high, log=True)
             for name, (low, high) in data["space"].items()}
    study = optuna.create_study(study_name=data["study"], direction=data["direction"])
    for trial in data["trials"]:
        state = optuna.trial.TrialState[trial["state"]]
        if not state.is_finished():
            continue
        study.add_trial(optuna.trial.create_trial(
            state=state, params=trial["factors"], distributions={n: space[n] for n in trial["factors"]},
            value=trial["value"],  # a pruned trial's is its last report
            intermediate_values={int(step): value for step, value in trial["intermediate"].items()},
            user_attrs={"executions": trial["executions"], "successes": trial["successes"]}))
    return study


def best_trial(study_json: str | Path, demo_sha256: str | None = None) -> dict[str, Any]:
    """The best trial's entry of `study_json` (number, factors, overrides, value, ...); a study
    with no complete trial, or of another demonstration than `demo_sha256` (when given), is a
    ParameterError."""
    data = json.loads(Path(study_json).read_text())
    if demo_sha256 is not None and data.get("demo_sha256") not in (None, demo_sha256):
        raise ParameterError(f"{study_json} tuned another demonstration (sha256 {str(data['demo_sha256'])[:8]}...) "
                             f"than the one given ({demo_sha256[:8]}...)")
    best = next((t for t in data["trials"] if t["number"] == data.get("best_trial")), None)
    if best is None:
        raise ParameterError(f"{study_json}: no finished trial to judge")
    return best


def tuned_control(study_json: str | Path, demo_sha256: str | None = None) -> dict[str, Any]:
    """The ControlOptions fields of the study's best trial: its params and time_warp, registered
    like every execution of the search (`unit_specs`)."""
    return _registered(best_trial(study_json, demo_sha256)["overrides"])


def _registered(overrides: Mapping[str, Mapping[str, float]] | None) -> dict[str, Any]:
    return {"register_references": True, **{k: v for k, v in dict(overrides or {}).items() if v}}


def heldout_specs(study_json: str | Path, demo: str | Path = "", demo_sha256: str | None = None
                  ) -> dict[str, list[TrialSpec]]:
    """The held-out units of each setting (`tuned`: the study's best trial, `p_tau x2`: the
    hand-picked setting, `replay`), all registered, seeds HELDOUT_SEEDS x DIRECTIONS at BASE_ERROR,
    paired by position. `demo_sha256` defaults to the study's demonstration."""
    best = best_trial(study_json, demo_sha256)
    sha = json.loads(Path(study_json).read_text()).get("demo_sha256") if demo_sha256 is None else demo_sha256
    settings = {"tuned": ("normal", best["overrides"]), "p_tau x2": ("normal", HAND_PICKED), "replay": ("replay", None)}
    return {name: unit_specs(demo, sha, HELDOUT_SEEDS, condition, overrides)
            for name, (condition, overrides) in settings.items()}


def heldout_outcomes(study_json: str | Path, records: Iterable[Mapping[str, Any]]) -> dict[str, list[bool]]:
    """Both constraints inserted, per setting and held-out unit (heldout_specs' order), from the
    trial lines `records` (e.g. heldout_trials.jsonl's); a unit without its line is a ParameterError."""
    by_key = {record["key"]: record for record in records}
    outcomes = {}
    for name, specs in heldout_specs(study_json).items():
        missing = [spec for spec in specs if spec.key not in by_key]
        if missing:
            raise ParameterError(f"the held-out lines lack {len(missing)} of the {len(specs)} units of {name!r} "
                                 f"(first: seed {missing[0].seed} {missing[0].options.perturbation.direction}); "
                                 "run `dlomimic experiment tune-judge`")
        outcomes[name] = [succeeded(by_key[spec.key]["result"]) for spec in specs]
    return outcomes


def format_heldout(study_json: str | Path, outcomes: Mapping[str, Sequence[bool]]) -> str:
    """heldout.md: the rates with their 95% Wilson intervals and the exact McNemar test of each pair."""
    best = best_trial(study_json)
    lines = ["# Tuned gains on held-out units", "",
             f"Seeds {HELDOUT_SEEDS[0]}..{HELDOUT_SEEDS[-1]} x the base moved {BASE_ERROR * 1000:g} mm towards and away "
             "from the testbed (x+, x-), every setting with the reference registration; the tuned setting is trial "
             f"{best['number']} of the study (training value {best['value']:.3f}): "
             + ", ".join(f"{k} = {v:g}" for part in best["overrides"].values() for k, v in part.items()) + ".", "",
             "| setting | both constraints (95% Wilson) |", "|---|---|"]
    lines += [f"| {name} | {RateSummary.of(o)} |" for name, o in outcomes.items()]
    lines += ["", "Exact McNemar on the paired units (b: only the first inserts, c: only the second):", "",
              "| pair | b / c | p |", "|---|---|---|"]
    names = list(outcomes)
    for i, first in enumerate(names):
        for second in names[i + 1:]:
            b, c, p = mcnemar_exact(outcomes[first], outcomes[second])
            lines.append(f"| {first} vs {second} | {b} / {c} | {p:.3g} |")
    return "\n".join(lines) + "\n"


def judge_heldout(demo: str | Path, study_json: str | Path, out: str | Path, *, workers: int = 1,
                  scheduler: str | None = None, trial_function: TrialFunction = run_execution_trial,
                  on_trial: TrialProgress | None = None, demo_sha256: str | None = None) -> str:
    """The best trial of `study_json`, the hand-picked p_tau x2 and the replay, all registered, on
    the held-out units (seeds 10..29 x DIRECTIONS at BASE_ERROR), paired; writes
    `out`/heldout_trials.jsonl and `out`/heldout.md (`format_heldout`) and returns the Markdown."""
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    specs = heldout_specs(study_json, demo, sha)
    interleaved = [spec for unit in zip(*specs.values()) for spec in unit]
    records = run_trials(interleaved, trial_function, cache=Path(out) / "heldout_trials.jsonl", workers=workers,
                         scheduler=scheduler, on_trial=on_trial)
    text = format_heldout(study_json, heldout_outcomes(study_json, records))
    (Path(out) / "heldout.md").write_text(text)
    return text
