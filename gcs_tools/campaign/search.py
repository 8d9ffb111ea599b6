"""The three kinds of campaign: sampled, worst-case search, fair tuning.

Searches use :func:`scipy.optimize.differential_evolution` with ``workers=`` a map over the
Dask cluster: each generation's population is flown in parallel. Row ids are given in the
order the optimiser asks for runs; the optimiser is seeded and deterministic, so a resumed
search asks for the same runs in the same order and finds them in the table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from gcs_tools.campaign.runner import Engine
from gcs_tools.campaign.sampling import draw, make_sample, plan_samples
from gcs_tools.campaign.spec import CampaignSpec, Dimension


def run_sampled(engine: Engine, spec: CampaignSpec) -> dict[str, Any]:
    """A "sample" campaign: every planned run."""
    runs = plan_samples(spec)
    engine.progress.grow(len(runs))
    engine.evaluate(runs)
    return {"kind": "sample", "runs": len(runs)}


class _RowCounter:
    def __init__(self) -> None:
        self.next = 0

    def take(self, n: int = 1) -> int:
        first = self.next
        self.next += n
        return first


def _values(dims: Iterable[Dimension], x: np.ndarray) -> dict[str, Any]:
    return {d.name: int(round(v)) if d.integer else float(v) for d, v in zip(dims, x, strict=True)}


def _evolve(
    cost_of_population: Callable[[list[np.ndarray]], list[float]],
    dims: list[Any],
    maxiter: int,
    popsize: int,
    seed: int,
    integer: list[bool],
) -> tuple[Any, list[dict[str, float]]]:
    history: list[dict[str, float]] = []

    def mapper(func: Any, population: Iterable[np.ndarray]) -> list[float]:
        return cost_of_population([np.asarray(x) for x in population])

    def never(x: np.ndarray) -> float:  # every evaluation goes through the mapper
        raise AssertionError("differential_evolution evaluated outside the cluster map")

    def record(intermediate_result: Any) -> None:
        history.append({"generation": len(history) + 1, "best": float(intermediate_result.fun)})

    result = differential_evolution(
        never,
        [(d.low, d.high) for d in dims],
        maxiter=maxiter,
        popsize=popsize,
        rng=np.random.default_rng(seed),
        workers=mapper,
        updating="deferred",
        polish=False,
        tol=0.0,
        atol=0.0,
        callback=record,
        integrality=integer if any(integer) else None,
    )
    return result, history


def run_search(engine: Engine, spec: CampaignSpec) -> dict[str, Any]:
    """The worst-case search (maximise the objective), then as many Monte Carlo runs."""
    search = spec.search
    assert search is not None
    dims = list(spec.dimensions)
    rows = _RowCounter()
    evaluated: list[dict[str, Any]] = []

    def costs(population: list[np.ndarray]) -> list[float]:
        first = rows.take(len(population))
        samples = [
            make_sample(
                spec, search.controller, _values(dims, x), first + i, first + i, "search", first + i
            )
            for i, x in enumerate(population)
        ]
        engine.progress.grow(len(samples))
        flown = engine.evaluate(samples)
        evaluated.extend(flown)
        return [-float(r["objective"]) for r in flown]

    result, history = _evolve(
        costs, dims, search.maxiter, search.popsize, search.seed, [d.integer for d in dims]
    )
    worst = max(evaluated, key=lambda r: r["objective"])
    summary: dict[str, Any] = {
        "kind": "search",
        "controller": search.controller,
        "objective": search.objective.weights,
        "evaluations": len(evaluated),
        "generations": len(history),
        "convergence": [{**h, "best": -h["best"]} for h in history],
        "worst": {"row": worst["row"], "objective": worst["objective"]},
        "worst_values": _values(dims, result.x),
    }
    if search.compare_monte_carlo:
        n = len(evaluated)
        values = draw(dims, "monte_carlo", n, search.seed)
        first = rows.take(n)
        samples = [
            make_sample(spec, search.controller, v, first + i, i, "monte_carlo")
            for i, v in enumerate(values)
        ]
        engine.progress.grow(n)
        mc = engine.evaluate(samples)
        mc_worst = max(mc, key=lambda r: r["objective"])
        summary["monte_carlo"] = {
            "runs": n,
            "worst": {"row": mc_worst["row"], "objective": mc_worst["objective"]},
            "search_finds_worse": bool(worst["objective"] > mc_worst["objective"]),
        }
    return summary


def run_tuning(engine: Engine, spec: CampaignSpec) -> dict[str, Any]:
    """Tune each controller's own gains with the same optimiser and budget; test both."""
    tuning = spec.tuning
    assert tuning is not None
    dims = list(spec.dimensions)
    train = draw(dims, "monte_carlo", tuning.train_n, tuning.train_seed)
    test = draw(dims, "monte_carlo", tuning.test_n, tuning.test_seed)
    rows = _RowCounter()
    summary: dict[str, Any] = {"kind": "tuning", "controllers": {}}
    candidates = _RowCounter()
    for controller in spec.controllers:
        gains = [g for g in tuning.gains if g.controller == controller]
        spent = [0]

        def costs(
            population: list[np.ndarray],
            gains: list[Any] = gains,
            controller: str = controller,
            spent: list[int] = spent,
        ) -> list[float]:
            samples = []
            for x in population:
                cand = candidates.take()
                gain_values = {g.name: float(v) for g, v in zip(gains, x, strict=True)}
                first = rows.take(len(train))
                for i, v in enumerate(train):
                    samples.append(
                        make_sample(
                            spec, controller, {**v, **gain_values}, first + i, i, "train", cand
                        )
                    )
            engine.progress.grow(len(samples))
            flown = engine.evaluate(samples)
            spent[0] += len(flown)
            per = len(train)
            return [
                float(np.mean([r["objective"] for r in flown[k * per : (k + 1) * per]]))
                for k in range(len(population))
            ]

        result, history = _evolve(
            costs, gains, tuning.maxiter, tuning.popsize, tuning.seed, [False] * len(gains)
        )
        summary["controllers"][controller] = {
            "gains": {g.name: float(v) for g, v in zip(gains, result.x, strict=True)},
            "train_cost": float(result.fun),
            "runs": spent[0],
            "convergence": history,
        }
    for phase in ("test_shared", "test_tuned"):
        for controller in spec.controllers:
            tuned = summary["controllers"][controller]["gains"] if phase == "test_tuned" else {}
            first = rows.take(len(test))
            samples = [
                make_sample(spec, controller, {**v, **tuned}, first + i, i, phase)
                for i, v in enumerate(test)
            ]
            engine.progress.grow(len(samples))
            flown = engine.evaluate(samples)
            costs_ = [r["objective"] for r in flown]
            summary["controllers"][controller][phase] = {
                "mean_cost": float(np.mean(costs_)),
                "pass_rate": float(np.mean([r["passed"] for r in flown])),
                "diverged": int(sum(r["diverged"] for r in flown)),
            }
    for c in summary["controllers"].values():
        for key in ("train_cost",):
            if not math.isfinite(c[key]):
                c[key] = None
    return summary


RUNNERS = {"sample": run_sampled, "search": run_search, "tuning": run_tuning}
