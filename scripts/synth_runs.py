#!/usr/bin/python3
"""Synthetic sweep folders for tests and benchmarks of the report (nothing is trained).

    /usr/bin/python3 scripts/synth_runs.py /tmp/synth --seeds 1000 [--envs cartpole,mountaincar,acrobot]
                    [--models mlp,cheb4,cheb6,cheb8] [--seed 0] [--weights] [--jobs 2]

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
from dataclasses import dataclass
from multiprocessing import get_context

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402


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

CURVE_HEADER = ("episode,env_steps,return,shaped_return,length,epsilon,mean_loss,mean_q,"
                "clamp_fraction,wall_s\n")
EVAL_HEADER = "episode,env_steps,eval_mean,eval_std,eval_min,eval_max,eval_episodes,wall_s\n"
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


def learning_curve(spec, model, rng):
    """Per-episode training returns (floats holding integers) and the greedy level per episode."""
    mean, sd = spec.levels.get(model, spec.levels["mlp"])
    n = spec.episodes
    e = np.arange(1, n + 1)
    never = rng.random() < spec.never
    plateau = spec.low if never else float(np.clip(rng.normal(mean, sd), spec.low, spec.high))
    mid = max(10.0, rng.normal(*spec.midpoint))
    level = spec.low + (plateau - spec.low) / (1 + np.exp(-(e - mid) / (0.2 * mid)))
    learned = np.clip(4 * (level - spec.low) / (spec.high - spec.low), 0.2, 1)
    noise = rng.normal(0, spec.noise, n) * learned
    returns = np.clip(np.rint(level + noise), spec.low, spec.high)
    progress = (level - spec.low) / (plateau - spec.low) if plateau > spec.low else 0 * level
    greedy = np.clip(level + 0.3 * (spec.high - plateau) * progress, spec.low, spec.high)
    return returns, greedy


def episode_lengths(spec, returns):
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
        return "missing"
    status = "diverged" if fate < 0.005 else "partial" if fate < 0.006 else "completed"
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
    if status != "completed":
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
    if status == "completed" and points[-1] != episodes:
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
    if status == "partial":   # cut off before chdqn wrote its summary
        return status
    window = 100
    avgs = (np.convolve(returns, np.ones(window), "valid") / window
            if returns.size >= window else np.array([]))
    solved = np.flatnonzero(avgs >= spec.threshold)
    feats = features(spec, model)
    summary = {
        "best_avg": float(avgs.max()) if avgs.size else None,
        "diverged_at_step": int(steps[-1]) if status == "diverged" else None,
        "env": cr.env_title(spec.label),
        "env_steps": int(steps[-1]),
        "episodes": episodes,
        "feature_dim": feats,
        "final_eval": final_eval if status == "completed" else None,
        "final_score": float(np.mean(returns[-window:])),
        "gradient_updates": int(max(0, steps[-1] - 999)),
        "message": "non-finite loss" if status == "diverged" else "",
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
            done = all(s in ("completed", "diverged") for s in st)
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
    a = ap.parse_args()
    envs = a.envs.split(",")
    for e in envs:
        if e not in ENV_SPECS:
            raise SystemExit(f"synth_runs.py: unknown env {e!r} (one of {', '.join(ENV_SPECS)})")
    counts = generate(a.root, a.seeds, envs, a.models.split(","), a.seed, a.weights, a.jobs)
    print(f"synth_runs: {a.root}: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))


if __name__ == "__main__":
    main()
