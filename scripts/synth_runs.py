#!/usr/bin/python3
"""Synthetic sweep folders for tests and benchmarks of the report (nothing is trained).

    /usr/bin/python3 scripts/synth_runs.py /tmp/synth --seeds 1000 [--envs cartpole,mountaincar,acrobot]
                    [--models mlp,cheb4,cheb6,cheb8] [--seed 0] [--weights] [--jobs 2]
    /usr/bin/python3 scripts/synth_runs.py /tmp/v2 --shape v2 --seeds 30
    /usr/bin/python3 scripts/synth_runs.py /tmp/v2_tune --shape v2_tune --seeds 5

--shape paper (default): the committed paper sweeps' layout, below. --shape v2: the v2
evaluation sweep of docs/protocol.md (experiments/sweeps/v2.yaml): 4 envs (Pendulum too),
the v2 models (mlp, cheb4/6/8, mlp_norm, mlp_wide, fourier, fourier_coupled; not
acrobot/fourier_coupled), step budgets with 10 greedy evaluation points at fixed env steps of 20
episodes each (eval.csv rows as src/dqn/run.cpp writes them: `episode` is the number of episodes
completed at that step), config_version 2 configs, per-model learning rates (as if tuned).
--shape v2_tune: the tuning sweep (v2_tune.yaml): the same cells at every grid point, folders
<env>/<model>/<point>/seed<k>, seeds from 100, learning rate in {2.5e-4, 5e-4, 1e-3} and on
MountainCar epsilon decay in {25k, 50k, 100k, 200k}; a point's level depends on its values, so
the best point is known. The v2 shapes have no missing or cut-off runs (about 0.3% diverge).

Writes what `experiments/run_sweep.sh` leaves behind, in chdqn's formats (src/dqn/run_files.cpp,
the resolved config of src/config): <root>/plan.tsv, <root>/<env>/<model>/job.yaml and
<root>/<env>/<model>/seed<k>/{config.yaml, curve.csv, eval.csv, summary.json} (plus model.pt and
.lock with --weights, sized like chdqn's). Budgets, evaluation schedules and thresholds are the
committed paper sweeps' (CartPole and Acrobot 500 episodes, MountainCar 2,000).

The curves are plausible, not learned: each run's training return follows a logistic rise
from the env's starting return to a per-seed plateau (drawn around a per-model level), with
per-episode noise, rounded and clipped to the env's range; greedy evaluations sit near the
curve. Some seeds never learn (MountainCar), and by default about 0.3% of the runs diverge, 0.2%
are planned but missing and 0.1% are cut off without a summary.json (partial), so the report's
bookkeeping paths run too.

Deterministic: every run draws from numpy.random.default_rng([seed, env, model, run seed]), so
the same arguments give byte-identical folders, and a run's config.yaml, curve.csv and eval.csv
do not depend on how many seeds, envs or models are generated beside it (seeds 0-9 of a
1,000-seed sweep are the 10-seed sweep's; summary.json's `population` is the cell's seed
count).
"""

import argparse
import json
import os
import sys
from dataclasses import dataclass, replace
from multiprocessing import get_context

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
from formats import COMPLETED, CURVE_HEADER, DIVERGED, DONE, EVAL_HEADER, PARTIAL  # noqa: E402


@dataclass(frozen=True)
class EnvSpec:
    """One environment as the committed paper sweeps ran it, and how its synthetic curves look."""
    label: str
    episodes: int            # budget.episodes
    eval_every: int          # evaluation.every_episodes
    checkpoint_every: int
    threshold: float         # solve.threshold
    low: float               # the worst return of an episode (and the starting level)
    high: float              # the best return of an episode
    normalizer: str          # the config's normalizer block
    hidden: int
    learning_rate: str
    decay_steps: int
    shaping: str             # reward_shaping kind
    coef: str
    features: int            # state dimension (feature_dim of the MLP)
    noise: float             # per-episode sd of the training return at the plateau
    midpoint: tuple          # (mean, sd) of the learning midpoint, episodes
    levels: dict             # model -> (mean, sd) of the plateau over seeds
    never: float = 0.0       # probability that a seed never learns (stays at `low`)
    steps: int = 0           # v2: budget.steps (budget.episodes 0)
    eval_every_steps: int = 0
    degree: int = 4          # v2: the reference degree of the controls
    actions: int = 3
    integer_returns: bool = True


ENV_SPECS = {e.label: e for e in [
    EnvSpec("cartpole", 500, 50, 100, 475, 9, 500,
            "  low: [-2.4, -3, -0.20943951023931953, -3.5]\n"
            "  high: [2.4, 3, 0.20943951023931953, 3.5]\n",
            64, "0.00025", 10000, "none", "0", 4, 60.0, (150, 40),
            {"mlp": (260, 80), "cheb4": (370, 90), "cheb6": (425, 40), "cheb8": (410, 80)}),
    EnvSpec("mountaincar", 2000, 100, 200, -110, -200, -83,
            "  low: [-1.2, -0.07]\n  high: [0.6, 0.07]\n",
            64, "0.001", 200000, "none", "0", 2, 12.0, (900, 250),
            {"mlp": (-125, 9), "cheb4": (-117, 9), "cheb6": (-114, 3), "cheb8": (-116, 3)},
            never=0.05),
    EnvSpec("acrobot", 500, 50, 100, -100, -500, -60,
            "  low: [-1, -1, -1, -1, -12.566370614359172, -28.274333882308138]\n"
            "  high: [1, 1, 1, 1, 12.566370614359172, 28.274333882308138]\n",
            128, "0.0005", 20000, "height_bonus", "0.1", 6, 20.0, (60, 20),
            {"mlp": (-90, 4), "cheb4": (-91, 3), "cheb6": (-87, 3), "cheb8": (-92, 4)}),
]}

# The v2 study (docs/protocol.md): step budgets, 10 fixed greedy evaluation points, Pendulum.
V2_LEVELS = {   # model -> plateau offset from the env's mlp level, in units of its sd
    "mlp": 0.0, "cheb4": 1.2, "cheb6": 1.0, "cheb8": 0.6, "mlp_norm": 0.3, "mlp_wide": 0.1,
    "fourier": 1.1, "fourier_coupled": -0.5}
V2_MODELS = tuple(V2_LEVELS)
V2_SKIP = {("acrobot", "fourier_coupled")}


def _v2(spec, steps, every, degree, decay, actions, **kw):
    mean, sd = spec.levels["mlp"]
    levels = {m: (mean + off * sd, sd) for m, off in V2_LEVELS.items()}
    return replace(spec, steps=steps, eval_every_steps=every, degree=degree, decay_steps=decay,
                   actions=actions, levels=levels, episodes=0, eval_every=0, **kw)


V2_SPECS = {
    "cartpole": _v2(ENV_SPECS["cartpole"], 100_000, 10_000, 4, 10_000, 2, midpoint=(120, 30)),
    "mountaincar": _v2(ENV_SPECS["mountaincar"], 300_000, 30_000, 4, 100_000, 3, midpoint=(500, 150)),
    "acrobot": _v2(ENV_SPECS["acrobot"], 100_000, 10_000, 8, 20_000, 3),
    "pendulum": EnvSpec("pendulum", 0, 0, 100, -200, -1500, -100,
                        "  low: [-1, -1, -8]\n  high: [1, 1, 8]\n", 64, "0.0005", 20_000, "none",
                        "0", 3, 60.0, (150, 40), {m: (-330 + off * 110, 110) for m, off in
                                                  V2_LEVELS.items()},
                        never=0.02, steps=100_000, eval_every_steps=10_000, degree=4, actions=5,
                        integer_returns=False),
}
LEARNING_RATES = ("2.5e-4", "5.0e-4", "1.0e-3")
DECAYS = (25_000, 50_000, 100_000, 200_000)


def v2_points(env):
    """The tuning grid of an env: [point folder name] (v2_tune.yaml)."""
    if env == "mountaincar":
        return [f"dqn.learning_rate={lr},exploration.decay_steps={d}"
                for lr in LEARNING_RATES for d in DECAYS]
    return [f"dqn.learning_rate={lr}" for lr in LEARNING_RATES]


def point_effect(env, model, point):
    """How far (in plateau sd) a grid point moves a model's level: one best point per cell,
    chosen by (env, model) so that the models' best points differ."""
    values = dict(item.split("=") for item in point.split(","))
    best = sum(ord(c) for c in env + model) % len(LEARNING_RATES)
    lr = LEARNING_RATES.index(values["dqn.learning_rate"])
    effect = -0.8 * abs(lr - best)
    if "exploration.decay_steps" in values:
        effect -= 0.5 * abs(DECAYS.index(int(values["exploration.decay_steps"])) - 1)
    return effect


def tuned(env, model):
    """The hyperparameters a v2 evaluation cell runs with (as if chosen by select_tuned.py)."""
    best = sum(ord(c) for c in env + model) % len(LEARNING_RATES)
    out = {"dqn.learning_rate": LEARNING_RATES[best]}
    if env == "mountaincar":
        out["exploration.decay_steps"] = str(DECAYS[1])
    return out

CONFIG = """\
# Resolved by chdqn: every key with the value this run used (docs/configuration.md).
env: {env_id}
seed: {seed}
run_name: "{{env}}/{{model}}/seed{{seed}}"
out_dir: {out_dir}
network:
  model: {model}
  basis: {basis}
  degree: {degree}
  hidden: [{hidden}, {hidden}]
  activation: relu
  normalize_input: false
  match_chebyshev_parameters: false
normalizer:
{normalizer}dqn:
  gamma: 0.99
  learning_rate: {learning_rate}
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_eps: 1e-08
  batch_size: 64
  replay_capacity: 50000
  target_update_every: 500
  learning_starts: 1000
  train_every: 1
  loss: mse
  huber_delta: 1
  max_grad_norm: 0
exploration:
  epsilon_start: 1
  epsilon_end: 0.05
  decay_steps: {decay_steps}
budget:
  episodes: {episodes}
  steps: 0
evaluation:
  every_episodes: {eval_every}
  episodes: 10
checkpoint:
  every_episodes: {checkpoint_every}
reward_shaping:
  kind: {shaping}
  coef: {coef}
solve:
  threshold: {threshold:g}
  window: 100
score_window: 100
threads: 1
"""

CONFIG_V2 = """\
# Resolved by chdqn: every key with the value this run used (docs/configuration.md).
config_version: 2
env: {env_id}
seed: {seed}
run_name: "{{env}}/{{model}}/seed{{seed}}"
out_dir: {out_dir}
network:
  model: {model}
  basis: {basis}
  degree: {degree}
  hidden: [{hidden}, {hidden}]
  activation: relu
  normalize_input: {normalize}
  match_chebyshev_parameters: {match}
  implementation: fast
normalizer:
{normalizer}dqn:
  gamma: 0.99
  learning_rate: {learning_rate}
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_eps: 1e-08
  batch_size: 64
  replay_capacity: 50000
  target_update_every: 500
  learning_starts: 1000
  train_every: 1
  loss: mse
  huber_delta: 1
  max_grad_norm: 0
exploration:
  epsilon_start: 1
  epsilon_end: 0.05
  decay_steps: {decay_steps}
budget:
  episodes: 0
  steps: {steps}
evaluation:
  every_episodes: 0
  every_steps: {eval_every}
  episodes: 20
checkpoint:
  every_episodes: {checkpoint_every}
reward_shaping:
  kind: {shaping}
  coef: {coef}
solve:
  threshold: {threshold:g}
  window: 100
{pendulum}score_window: 100
threads: 1
"""


def basis_of(model):
    return ("none" if model.startswith("mlp") else "chebyshev" if model.startswith("cheb")
            else model)


def v2_config(spec, model, seed, sweep_dir, hp):
    """The resolved config.yaml of a v2 run with hyperparameters `hp` ({key: value text})."""
    lr = hp.get("dqn.learning_rate", spec.learning_rate)
    return CONFIG_V2.format(
        env_id=cr.env_title(spec.label), seed=seed, out_dir=sweep_dir, model=model,
        basis=basis_of(model), degree=degree(model) if model.startswith("cheb") else spec.degree,
        hidden=spec.hidden, normalize="true" if model == "mlp_norm" else "false",
        match="true" if model == "mlp_wide" else "false", normalizer=spec.normalizer,
        learning_rate=num(float(lr)), decay_steps=hp.get("exploration.decay_steps", spec.decay_steps),
        steps=spec.steps, eval_every=spec.eval_every_steps, checkpoint_every=spec.checkpoint_every,
        shaping=spec.shaping, coef=spec.coef, threshold=spec.threshold,
        pendulum="pendulum:\n  torque_levels: [-2, -1, 0, 1, 2]\n" if spec.label == "pendulum" else "")


MODEL_PT_OVERHEAD = 5165   # bytes of a chdqn model.pt beyond 4 per parameter (measured)


def degree(model):
    digits = "".join(ch for ch in model if ch.isdigit())
    return int(digits) if digits else 4


def features(spec, model):
    """feature_dim: the state for the MLP, (N + 1) values per state variable for Ch-DQN N."""
    return spec.features if model == "mlp" else spec.features * (degree(model) + 1)


def parameters(spec, model):
    f, h = features(spec, model), spec.hidden
    actions = {"cartpole": 2, "mountaincar": 3, "acrobot": 3}.get(spec.label, 3)
    return f * h + h + h * h + h + h * actions + actions


def num(v):
    """A float as chdqn writes it (fmt's "{}": shortest round trip, no ".0" on integers)."""
    s = repr(float(v))
    return s[:-2] if s.endswith(".0") else s


def learning_curve(spec, model, rng, n=None, shift=0.0):
    """Per-episode training returns (floats holding integers unless the env's are not) and the
    greedy level per episode; n episodes (default the episode budget); shift: the plateau's
    mean moved by this many sds."""
    mean, sd = spec.levels.get(model, spec.levels["mlp"])
    mean += shift * sd
    n = n or spec.episodes
    e = np.arange(1, n + 1)
    never = rng.random() < spec.never
    plateau = spec.low if never else float(np.clip(rng.normal(mean, sd), spec.low, spec.high))
    mid = max(10.0, rng.normal(*spec.midpoint))
    level = spec.low + (plateau - spec.low) / (1 + np.exp(-(e - mid) / (0.2 * mid)))
    learned = np.clip(4 * (level - spec.low) / (spec.high - spec.low), 0.2, 1)
    noise = rng.normal(0, spec.noise, n) * learned
    returns = level + noise
    returns = np.clip(np.rint(returns) if spec.integer_returns else returns, spec.low, spec.high)
    progress = (level - spec.low) / (plateau - spec.low) if plateau > spec.low else 0 * level
    greedy = np.clip(level + 0.3 * (spec.high - plateau) * progress, spec.low, spec.high)
    return returns, greedy


def episode_lengths(spec, returns):
    if spec.label == "pendulum":   # never terminates: truncated at 200 steps
        return np.full(returns.size, 200, dtype=np.int64)
    if spec.label == "cartpole":
        return returns.astype(np.int64)
    if spec.label == "acrobot":   # -1 per step, 0 on the terminating step
        return np.where(returns <= -500, 500, -returns + 1).astype(np.int64)
    return (-returns).astype(np.int64)   # mountaincar: -1 per step, 200 at most


def write_run(root, sweep_dir, spec, model, seed, n_seeds, base_seed, weights):
    """One run folder; returns its status ("missing" when none was written)."""
    env_i = list(ENV_SPECS).index(spec.label)
    model_i = sum(ord(c) * 31 ** i for i, c in enumerate(model)) % 2 ** 31
    rng = np.random.default_rng([base_seed, env_i, model_i, seed])
    fate = rng.random()
    if fate < 0.002:
        return cr.MISSING
    status = DIVERGED if fate < 0.005 else PARTIAL if fate < 0.006 else COMPLETED
    d = os.path.join(root, spec.label, model, f"seed{seed}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "config.yaml"), "w", encoding="utf-8") as f:
        f.write(CONFIG.format(env_id=cr.env_title(spec.label), seed=seed, out_dir=sweep_dir,
                              model=model, basis="none" if model == "mlp" else "chebyshev",
                              degree=degree(model), hidden=spec.hidden,
                              normalizer=spec.normalizer, learning_rate=spec.learning_rate,
                              decay_steps=spec.decay_steps, episodes=spec.episodes,
                              eval_every=spec.eval_every, checkpoint_every=spec.checkpoint_every,
                              shaping=spec.shaping, coef=spec.coef, threshold=spec.threshold))
    returns, greedy = learning_curve(spec, model, rng)
    episodes = spec.episodes
    if status != COMPLETED:
        episodes = int(rng.integers(spec.episodes // 10, spec.episodes))
        returns, greedy = returns[:episodes], greedy[:episodes]
    lengths = episode_lengths(spec, returns)
    steps = np.cumsum(lengths)
    sps = rng.uniform(200, 900)
    wall = steps / sps + rng.uniform(0, 0.05, episodes).cumsum()
    eps = np.maximum(0.05, 1 - 0.95 * steps / spec.decay_steps)
    loss = rng.gamma(2.0, 0.3, episodes)
    q = np.abs(spec.low) * -0.08 + rng.normal(0, 1, episodes)
    shaped = returns if spec.shaping == "none" else returns - lengths * rng.uniform(0.1, 0.2, episodes)
    clamp = (np.zeros(episodes) if model == "mlp"
             else np.round(np.clip(rng.normal(0.002, 0.004, episodes), 0, 1), 6))
    rows = [CURVE_HEADER]
    for i in range(episodes):
        learned = steps[i] > 1000
        rows.append(f"{i + 1},{steps[i]},{num(returns[i])},{num(shaped[i])},{lengths[i]},"
                    f"{num(eps[i])},{num(loss[i]) if learned else ''},"
                    f"{num(q[i]) if learned else ''},{num(clamp[i])},{wall[i]:.3f}\n")
    with open(os.path.join(d, "curve.csv"), "w", encoding="utf-8") as f:
        f.write("".join(rows))
    points = list(range(spec.eval_every, episodes + 1, spec.eval_every))
    if status == COMPLETED and points[-1] != episodes:
        points.append(episodes)
    evals = [EVAL_HEADER]
    final_eval = None
    for p in points:
        g = np.clip(np.rint(rng.normal(greedy[p - 1], spec.noise * 0.5, 10)), spec.low, spec.high)
        final_eval = float(np.mean(g))
        evals.append(f"{p},{steps[p - 1]},{num(final_eval)},{num(np.std(g))},{num(g.min())},"
                     f"{num(g.max())},10,{wall[p - 1] + 0.2:.3f}\n")
    with open(os.path.join(d, "eval.csv"), "w", encoding="utf-8") as f:
        f.write("".join(evals))
    if status == PARTIAL:   # cut off before chdqn wrote its summary
        return status
    window = 100
    avgs = (np.convolve(returns, np.ones(window), "valid") / window
            if returns.size >= window else np.array([]))
    solved = np.flatnonzero(avgs >= spec.threshold)
    feats = features(spec, model)
    summary = {
        "best_avg": float(avgs.max()) if avgs.size else None,
        "diverged_at_step": int(steps[-1]) if status == DIVERGED else None,
        "env": cr.env_title(spec.label),
        "env_steps": int(steps[-1]),
        "episodes": episodes,
        "feature_dim": feats,
        "final_eval": final_eval,   # the last evaluation, whatever the status (as chdqn)
        "final_score": float(np.mean(returns[-window:])),
        "gradient_updates": int(max(0, steps[-1] - 999)),
        "message": "non-finite loss" if status == DIVERGED else "",
        "model": model,
        "parameters": parameters(spec, model),
        "population": n_seeds,
        "replay_bytes": 50000 * (8 * feats + 13),
        "score_window": window,
        "seed": seed,
        "solve_threshold": float(spec.threshold),
        "solve_window": window,
        "solved_at_episode": int(solved[0]) + window if solved.size else None,
        "status": status,
        "steps_per_s": float(sps),
        "versions": {"blas": "/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3",
                     "chdqn": "0.1.0", "git_commit": "synthetic", "libtorch": "1.13.0"},
        "wall_s": float(wall[-1]),
    }
    with open(os.path.join(d, "summary.json"), "w", encoding="utf-8") as f:
        f.write(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    if weights:
        with open(os.path.join(d, "model.pt"), "wb") as f:
            f.write(rng.bytes(4 * parameters(spec, model) + MODEL_PT_OVERHEAD))
        with open(os.path.join(d, ".lock"), "w", encoding="utf-8") as f:
            f.write(f"{1000 + seed}\n")
    return status


def write_run_v2(root, sweep_dir, spec, model, seed, n_seeds, base_seed, point, hp, weights):
    """One run folder of the v2 shapes (step budget, fixed-step evaluation); returns its status."""
    env_i = list(V2_SPECS).index(spec.label)
    model_i = sum(ord(c) * 31 ** i for i, c in enumerate(model + point)) % 2 ** 31
    rng = np.random.default_rng([base_seed, 100 + env_i, model_i, seed])
    status = DIVERGED if rng.random() < 0.003 else COMPLETED
    d = os.path.join(root, spec.label, model, *([point] if point else []), f"seed{seed}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "config.yaml"), "w", encoding="utf-8") as f:
        f.write(v2_config(spec, model, seed, sweep_dir, hp))
    min_len = 200 if spec.label == "pendulum" else max(9, int(-spec.high) if spec.high < 0 else 9)
    n_max = spec.steps // min_len + 1
    shift = point_effect(spec.label, model, point) if point else 0.0
    returns, greedy = learning_curve(spec, model, rng, n_max, shift)
    lengths = episode_lengths(spec, returns)
    steps = np.cumsum(lengths)
    budget = spec.steps if status == COMPLETED else int(rng.integers(spec.steps // 10, spec.steps))
    episodes = int(np.searchsorted(steps, budget, side="right"))   # completed by the budget
    returns, greedy, lengths, steps = (a[:episodes] for a in (returns, greedy, lengths, steps))
    sps = rng.uniform(200, 900)
    wall = steps / sps + rng.uniform(0, 0.05, episodes).cumsum()
    decay = float(hp.get("exploration.decay_steps", spec.decay_steps))
    eps = np.maximum(0.05, 1 - 0.95 * steps / decay)
    loss = rng.gamma(2.0, 0.3, episodes)
    q = np.abs(spec.low) * -0.08 + rng.normal(0, 1, episodes)
    shaped = returns if spec.shaping == "none" else returns - lengths * rng.uniform(0.1, 0.2, episodes)
    clamp = (np.zeros(episodes) if basis_of(model) == "none" and model != "mlp_norm"
             else np.round(np.clip(rng.normal(0.002, 0.004, episodes), 0, 1), 6))
    rows = [CURVE_HEADER]
    for i in range(episodes):
        learned = steps[i] > 1000
        rows.append(f"{i + 1},{steps[i]},{num(returns[i])},{num(shaped[i])},{lengths[i]},"
                    f"{num(eps[i])},{num(loss[i]) if learned else ''},"
                    f"{num(q[i]) if learned else ''},{num(clamp[i])},{wall[i]:.3f}\n")
    with open(os.path.join(d, "curve.csv"), "w", encoding="utf-8") as f:
        f.write("".join(rows))
    evals = [EVAL_HEADER]
    final_eval = None
    for at in range(spec.eval_every_steps, budget + 1, spec.eval_every_steps):
        done = int(np.searchsorted(steps, at, side="right"))   # episodes completed at this step
        level = greedy[max(0, done - 1)] if done else spec.low
        g = rng.normal(level, spec.noise * 0.5, 20)
        g = np.clip(np.rint(g) if spec.integer_returns else g, spec.low, spec.high)
        final_eval = float(np.mean(g))
        t = (wall[done - 1] if done else 0.0) + 0.2
        evals.append(f"{done},{at},{num(final_eval)},{num(np.std(g))},{num(g.min())},"
                     f"{num(g.max())},20,{t:.3f}\n")
    with open(os.path.join(d, "eval.csv"), "w", encoding="utf-8") as f:
        f.write("".join(evals))
    window = 100
    avgs = (np.convolve(returns, np.ones(window), "valid") / window
            if returns.size >= window else np.array([]))
    solved = np.flatnonzero(avgs >= spec.threshold)
    feats = (spec.features if basis_of(model) == "none" else
             (spec.degree + 1) ** spec.features if model == "fourier_coupled" else
             spec.features * ((degree(model) if model.startswith("cheb") else spec.degree) + 1))
    h = spec.hidden
    params = feats * h + h + h * h + h + h * spec.actions + spec.actions
    summary = {
        "best_avg": float(avgs.max()) if avgs.size else None,
        "diverged_at_step": budget if status == DIVERGED else None,
        "env": cr.env_title(spec.label),
        "env_steps": budget,
        "episodes": episodes,
        "feature_dim": feats,
        "final_eval": final_eval,   # the last evaluation, whatever the status (as chdqn)
        "final_score": float(np.mean(returns[-window:])) if episodes else None,
        "gradient_updates": int(max(0, budget - 999)),
        "message": "non-finite loss" if status == DIVERGED else "",
        "model": model,
        "parameters": params,
        "population": n_seeds,
        "replay_bytes": 50000 * (8 * feats + 13),
        "score_window": window,
        "seed": seed,
        "solve_threshold": float(spec.threshold),
        "solve_window": window,
        "solved_at_episode": int(solved[0]) + window if solved.size else None,
        "status": status,
        "steps_per_s": float(sps),
        "versions": {"blas": "/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3",
                     "chdqn": "0.1.0", "git_commit": "synthetic", "libtorch": "1.13.0"},
        "wall_s": float(wall[-1]) if episodes else 0.0,
    }
    with open(os.path.join(d, "summary.json"), "w", encoding="utf-8") as f:
        f.write(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    if weights:
        with open(os.path.join(d, "model.pt"), "wb") as f:
            f.write(rng.bytes(4 * params + MODEL_PT_OVERHEAD))
    return status


def write_cell_v2(task):
    root, sweep_dir, env, model, seeds, base_seed, weights, point = task
    spec = V2_SPECS[env]
    hp = dict(item.split("=") for item in point.split(",")) if point else tuned(env, model)
    cell = os.path.join(root, env, model, *([point] if point else []))
    os.makedirs(cell, exist_ok=True)
    with open(os.path.join(cell, "job.yaml"), "w", encoding="utf-8") as f:
        f.write(v2_config(spec, model, seeds[0], sweep_dir, hp))
    return [write_run_v2(root, sweep_dir, spec, model, s, len(seeds), base_seed, point, hp, weights)
            for s in seeds]


def generate_v2(root, seeds=30, envs=tuple(V2_SPECS), models=V2_MODELS, base_seed=0,
                weights=False, jobs=1, tune=False):
    """Writes a v2-shaped sweep folder (tune: the tuning sweep, grid points and seeds from 100);
    returns {status: count}."""
    name = os.path.basename(os.path.normpath(root))
    sweep_dir = f"results/{name}"
    os.makedirs(root, exist_ok=True)
    seed_list = (list(range(100 if tune else 0, (100 if tune else 0) + seeds))
                 if isinstance(seeds, int) else list(seeds))
    tasks = [(root, sweep_dir, e, m, seed_list, base_seed, weights, p)
             for e in envs for m in models if (e, m) not in V2_SKIP
             for p in (v2_points(e) if tune else [""])]
    if jobs > 1:
        with get_context("fork").Pool(jobs) as pool:
            statuses = pool.map(write_cell_v2, tasks, chunksize=1)
    else:
        statuses = [write_cell_v2(t) for t in tasks]
    with open(os.path.join(root, "plan.tsv"), "w", encoding="utf-8") as f:
        f.write(f"# sweep {name} {sweep_dir}\n")
        f.write("job\tstatus\tenv\tmodel\tseeds\test_steps\tconfig\trun_dirs\tbudget_episodes\n")
        for (_, _, e, m, _, _, _, p), st in zip(tasks, statuses):
            cell = f"{sweep_dir}/{e}/{m}" + (f"/{p}" if p else "")
            dirs = ",".join(f"{cell}/seed{s}" for s in seed_list)
            f.write(f"{e}/{m}{'/' + p if p else ''}\tdone\t{e}\t{m}\t{','.join(map(str, seed_list))}\t"
                    f"{V2_SPECS[e].steps * len(seed_list)}\t{cell}/job.yaml\t{dirs}\t0\n")
    counts = {}
    for st in statuses:
        for x in st:
            counts[x] = counts.get(x, 0) + 1
    return counts


def write_cell(task):
    root, sweep_dir, env, model, seeds, base_seed, weights = task
    spec = ENV_SPECS[env]
    cell = os.path.join(root, env, model)
    os.makedirs(cell, exist_ok=True)
    with open(os.path.join(cell, "job.yaml"), "w", encoding="utf-8") as f:
        f.write(CONFIG.format(env_id=cr.env_title(env), seed=seeds[0], out_dir=sweep_dir, model=model,
                              basis="none" if model == "mlp" else "chebyshev", degree=degree(model),
                              hidden=spec.hidden, normalizer=spec.normalizer,
                              learning_rate=spec.learning_rate, decay_steps=spec.decay_steps,
                              episodes=spec.episodes, eval_every=spec.eval_every,
                              checkpoint_every=spec.checkpoint_every, shaping=spec.shaping,
                              coef=spec.coef, threshold=spec.threshold))
    return [write_run(root, sweep_dir, spec, model, s, len(seeds), base_seed, weights) for s in seeds]


def generate(root, seeds=1000, envs=("cartpole", "mountaincar", "acrobot"),
             models=("mlp", "cheb4", "cheb6", "cheb8"), base_seed=0, weights=False, jobs=1):
    """Writes the sweep folder `root`; returns {status: count}."""
    name = os.path.basename(os.path.normpath(root))
    sweep_dir = f"results/{name}"
    os.makedirs(root, exist_ok=True)
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    tasks = [(root, sweep_dir, e, m, seed_list, base_seed, weights) for e in envs for m in models]
    if jobs > 1:
        with get_context("fork").Pool(jobs) as pool:
            statuses = pool.map(write_cell, tasks, chunksize=1)
    else:
        statuses = [write_cell(t) for t in tasks]
    with open(os.path.join(root, "plan.tsv"), "w", encoding="utf-8") as f:
        f.write(f"# sweep {name} {sweep_dir}\n")
        f.write("job\tstatus\tenv\tmodel\tseeds\test_steps\tconfig\trun_dirs\tbudget_episodes\n")
        for (_, _, e, m, _, _, _), st in zip(tasks, statuses):
            spec = ENV_SPECS[e]
            done = all(s in DONE for s in st)
            dirs = ",".join(f"{sweep_dir}/{e}/{m}/seed{s}" for s in seed_list)
            f.write(f"{e}/{m}\t{'done' if done else 'pending'}\t{e}\t{m}\t"
                    f"{','.join(map(str, seed_list))}\t{spec.episodes * 200}\t"
                    f"{sweep_dir}/{e}/{m}/job.yaml\t{dirs}\t{spec.episodes}\n")
    counts = {}
    for st in statuses:
        for s in st:
            counts[s] = counts.get(s, 0) + 1
    return counts


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="sweep folder to write (e.g. /tmp/synth)")
    ap.add_argument("--seeds", type=int, default=1000, help="seeds per (env, model) cell")
    ap.add_argument("--envs", default="cartpole,mountaincar,acrobot")
    ap.add_argument("--models", default="mlp,cheb4,cheb6,cheb8")
    ap.add_argument("--seed", type=int, default=0, help="generator seed")
    ap.add_argument("--weights", action="store_true",
                    help="also model.pt and .lock, sized like chdqn's")
    ap.add_argument("--jobs", type=int, default=1, help="processes")
    ap.add_argument("--shape", choices=("paper", "v2", "v2_tune"), default="paper",
                    help="paper: the committed paper sweeps; v2 / v2_tune: docs/protocol.md's "
                         "evaluation / tuning sweep (--envs and --models default to the study's)")
    a = ap.parse_args()
    if a.shape != "paper":
        envs = a.envs.split(",") if a.envs != ap.get_default("envs") else list(V2_SPECS)
        models = a.models.split(",") if a.models != ap.get_default("models") else list(V2_MODELS)
        for e in envs:
            if e not in V2_SPECS:
                raise SystemExit(f"synth_runs.py: unknown env {e!r} (one of {', '.join(V2_SPECS)})")
        counts = generate_v2(a.root, a.seeds, envs, models, a.seed, a.weights, a.jobs,
                             tune=a.shape == "v2_tune")
        print(f"synth_runs: {a.root}: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
        return
    envs = a.envs.split(",")
    for e in envs:
        if e not in ENV_SPECS:
            raise SystemExit(f"synth_runs.py: unknown env {e!r} (one of {', '.join(ENV_SPECS)})")
    counts = generate(a.root, a.seeds, envs, a.models.split(","), a.seed, a.weights, a.jobs)
    print(f"synth_runs: {a.root}: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))


if __name__ == "__main__":
    main()
