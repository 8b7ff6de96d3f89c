"""Per-run metrics, one function each, computed from a run folder's files (chdqn_results.Run).

Final performance (higher is better; returns are the environment's, unshaped):
  last100       mean return of the last 100 training episodes (epsilon-greedy, epsilon_end):
                chdqn's `final_score` in summary.json, recomputed from curve.csv
  last50        mean return of the last 50 training episodes
  best100       best mean return over 100 consecutive training episodes (summary.json's
                `best_avg`)
  whole_run     mean return over every training episode
  greedy_final  mean of the last 3 greedy (epsilon = 0) evaluation points of eval.csv; the
                3- and 10-seed studies evaluate every 50 (CartPole, Acrobot) or 100
                (MountainCar) episodes with 10 episodes per point, the last point at the end
                of the run; the v2 study at 10 fixed env steps with 20 episodes per point
  greedy_auc    area under the greedy evaluation curve: the mean of eval_mean over every
                evaluation point (equally spaced, so the normalised area of the step curve)
Sample efficiency (episodes; lower is better; a run that never gets there counts as
budget + 1 (infinity when the budget is in steps, where budget + 1 could undercut a solve
elsewhere), worse than any run that does, so the rank tests keep it):
  solve_episode     the episode at which the trailing 100-episode training mean first reaches
                    the env's solve threshold (summary.json's `solved_at_episode`)
  first_eval_solve  the episode of the first greedy evaluation point whose mean reaches the
                    env's solve threshold

`MEASURES` gives each kind of claim its metrics: the primary one, the secondaries (a verdict is
"robust" only if it is the same under all of these) and others shown for sensitivity only. The
roles are docs/protocol.md's (the v2 protocol of issue 13): performance (greedy final; last 100,
best 100), efficiency (first greedy solve; training solve) and area (greedy AUC; whole run,
first greedy solve). A measure may mix directions (area: returns and an episode count): each
metric is oriented by its own `higher_is_better`.
"""

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


def _returns(run):
    return np.asarray(run.curve.get("return", []), dtype=float)


def _evals(run):
    return np.asarray(run.evals.get("eval_mean", []), dtype=float)


def last_mean(run, k):
    """Mean return of the last k training episodes (all of them if the run is shorter)."""
    r = _returns(run)
    return float(np.mean(r[-k:])) if r.size else math.nan


def last100(run):
    return last_mean(run, 100)


def last50(run):
    return last_mean(run, 50)


def best100(run, window=100):
    """Best mean return over `window` consecutive training episodes (the whole run if shorter).

    Window sums of integer returns are exact, so equal windows of different runs tie exactly."""
    r = _returns(run)
    if r.size == 0:
        return math.nan
    if r.size <= window:
        return float(np.mean(r))
    return float(np.lib.stride_tricks.sliding_window_view(r, window).sum(axis=1).max() / window)


def whole_run(run):
    r = _returns(run)
    return float(np.mean(r)) if r.size else math.nan


def greedy_final(run, points=3):
    """Mean of the last `points` greedy evaluation points."""
    e = _evals(run)
    return float(np.mean(e[-points:])) if e.size else math.nan


def greedy_auc(run):
    """Mean of eval_mean over every greedy evaluation point."""
    e = _evals(run)
    return float(np.mean(e)) if e.size else math.nan


def _never(run):
    """The value of a run that never solves: budget + 1 episodes, or infinity for a step budget."""
    episodes = (run.config.get("budget") or {}).get("episodes") or 0
    return float(episodes) + 1 if episodes else math.inf


def solved_in_training(run):
    return run.summary.get("solved_at_episode") is not None


def solve_episode(run):
    """summary.json's solved_at_episode, or `_never` if the run never solved."""
    v = run.summary.get("solved_at_episode")
    return float(v) if v is not None else _never(run)


def _first_greedy_hit(run):
    hit = np.flatnonzero(_evals(run) >= run.solve_threshold)
    return int(hit[0]) if hit.size else None


def solved_greedy(run):
    return _first_greedy_hit(run) is not None


def first_eval_solve(run):
    """Episode of the first greedy evaluation point at or above the solve threshold, or
    `_never` if none is."""
    i = _first_greedy_hit(run)
    return float(run.evals["episode"][i]) if i is not None else _never(run)


@dataclass(frozen=True)
class Metric:
    name: str
    title: str                       # short column title
    definition: str                  # one line, for the report
    higher_is_better: bool
    value: Callable                  # Run -> float
    solved: Callable = None          # for episode counts: Run -> did it get there at all


METRICS = {m.name: m for m in [
    Metric("greedy_final", "greedy final", "mean of the last 3 greedy evaluation points "
           "(epsilon = 0)", True, greedy_final),
    Metric("last100", "last 100", "mean return of the last 100 training episodes "
           "(chdqn's final_score)", True, last100),
    Metric("best100", "best 100", "best mean return over 100 consecutive training episodes",
           True, best100),
    Metric("last50", "last 50", "mean return of the last 50 training episodes", True, last50),
    Metric("whole_run", "whole run", "mean return over all training episodes", True,
           whole_run),
    Metric("greedy_auc", "greedy AUC", "mean greedy evaluation return over every evaluation "
           "point (area under the greedy curve)", True, greedy_auc),
    Metric("first_eval_solve", "first greedy solve", "episode of the first greedy evaluation "
           "point at the solve threshold (never: budget + 1 episodes; "
           "with a step budget, below every run that does)", False, first_eval_solve, solved_greedy),
    Metric("solve_episode", "training solve", "episode at which the 100-episode training mean "
           "reaches the solve threshold (never: budget + 1 episodes; "
           "with a step budget, below every run that does)", False, solve_episode, solved_in_training),
]}

MEASURES = {
    "performance": {"primary": "greedy_final", "secondary": ["last100", "best100"],
                    "other": ["last50", "whole_run", "greedy_auc"]},
    "efficiency": {"primary": "first_eval_solve", "secondary": ["solve_episode"],
                   "other": ["greedy_auc"]},
    # docs/protocol.md (v2): sample efficiency as the area under the greedy curve
    "area": {"primary": "greedy_auc", "secondary": ["whole_run", "first_eval_solve"],
             "other": []},
}


def measure_metrics(measure):
    """[(metric name, role)] for a measure, primary first."""
    m = MEASURES[measure]
    return ([(m["primary"], "primary")] + [(s, "secondary") for s in m["secondary"]]
            + [(o, "other") for o in m["other"]])


def values(runs, metric):
    """The metric over runs (np.array, in the runs' order)."""
    return np.array([METRICS[metric].value(r) for r in runs], dtype=float)


def oriented(x, metric):
    """Scores oriented so that higher is better (episode counts negated)."""
    x = np.asarray(x, dtype=float)
    return x if METRICS[metric].higher_is_better else -x


def is_episodes(metric):
    """Whether the metric is an episode count (with the never-solved convention)."""
    return METRICS[metric].solved is not None
