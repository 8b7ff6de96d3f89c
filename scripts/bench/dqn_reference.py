#!/usr/bin/env python3
"""chdqn's speed reference: the DQN a researcher would otherwise run, in Python + PyTorch.

A single-file DQN in the style of CleanRL's `cleanrl/dqn.py` (Huang et al. 2022), written for
this project with chdqn's settings, so that `scripts/bench_vs_pytorch.sh` can put the two side
by side on one machine. Run it with Debian's interpreter (`/usr/bin/python3`, `python3-torch`):

    /usr/bin/python3 scripts/bench/dqn_reference.py                       # MLP 4-64-64-2
    /usr/bin/python3 scripts/bench/dqn_reference.py --basis chebyshev     # Ch-DQN N=4

It prints `SPS: <env steps per second>` (the training loop: acting, env step, replay, training;
not the interpreter's start-up) and a summary of the episodes.

What it shares with cleanrl/dqn.py: the loop read top to bottom (linear epsilon schedule,
epsilon-greedy with `random.random()`, TD target r + gamma max_a' Q_target(s', a') (1 - term),
`F.mse_loss`, Adam, a hard target copy), the seeding (random, numpy, torch), truncation not
treated as termination (the real last observation is stored as s'), and the network computing
its own input features inside `forward` (so the Chebyshev features of 2 x 64 sampled states are
computed in every update, as a researcher would write it).

Where it follows chdqn instead (so both sides do the same work):
  * the settings default to chdqn's CartPole ones (experiments/configs/cartpole.yaml) with
    bench_vs_pytorch.sh's overrides: 20,000 steps, one gradient step per env step, batch 64,
    replay 50,000, C = 500, learning starts 1,000, lr 2.5e-4, epsilon 1 -> 0.05 over the first
    half of the steps, hidden 64-64, one thread;
  * the counting: with t = transitions stored so far, train when t >= learning_starts and
    t % train_frequency == 0, copy the target when t % C == 0 (CleanRL trains from
    global_step > learning_starts: two updates fewer in 20,000 steps);
  * Ch-DQN's input is chdqn's InputNormalizer and ChebyshevLayer (src/nets/features.*):
    z = clamp(s * scale + offset, -1, 1) with scale = 2 / (high - low) and
    offset = -1 - low * scale (float64, then float32), two single-rounding ops; then
    T0 = 1, T1 = z, T_n = (2 z) T_{n-1} - T_{n-2}, ordered T0(z1)..TN(z1), T0(z2)..;
  * one environment instead of CleanRL's SyncVectorEnv(num_envs=1) (whose autoreset semantics
    changed between Gymnasium 0.29 and 1.x): the episode end is handled by hand, the same way;
  * a numpy ring buffer instead of Stable-Baselines3's ReplayBuffer (same dtypes, same uniform
    sampling with replacement, np.random.randint(0, size, batch));
  * no tensorboard, wandb or tyro; CPU only.

The environment is Gymnasium's CartPole-v1 when `gymnasium` is importable; otherwise (Debian has
no Gymnasium package) `CartPoleV1` below, a line-for-line numpy port of Gymnasium 1.4.0's
cartpole.py with gymnasium.make's TimeLimit(500), checked step for step against the recorded
Gymnasium trajectories in tests/data/gymnasium by scripts/tests/test_dqn_reference.py.
"""

import argparse
import math
import random
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
import torch.optim as optim

# chdqn's CartPole normaliser bounds (experiments/configs/cartpole.yaml).
CARTPOLE_LOW = [-2.4, -3.0, -0.20943951023931953, -3.5]
CARTPOLE_HIGH = [2.4, 3.0, 0.20943951023931953, 3.5]


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=1, help="seeds random, numpy, torch and the env")
    p.add_argument("--env-id", default="CartPole-v1")
    p.add_argument("--env-backend", choices=["auto", "gymnasium", "numpy"], default="auto",
                   help="auto: Gymnasium if importable, else the numpy port of CartPole-v1")
    p.add_argument("--total-timesteps", type=int, default=20000, help="env steps")
    p.add_argument("--learning-rate", type=float, default=2.5e-4, help="Adam's learning rate")
    p.add_argument("--buffer-size", type=int, default=50000, help="replay capacity")
    p.add_argument("--gamma", type=float, default=0.99, help="discount")
    p.add_argument("--target-network-frequency", type=int, default=500, help="C, in env steps")
    p.add_argument("--batch-size", type=int, default=64, help="minibatch size")
    p.add_argument("--start-e", type=float, default=1.0, help="initial epsilon")
    p.add_argument("--end-e", type=float, default=0.05, help="final epsilon")
    p.add_argument("--exploration-fraction", type=float, default=0.5,
                   help="fraction of total-timesteps over which epsilon decays linearly")
    p.add_argument("--learning-starts", type=int, default=1000, help="transitions before training")
    p.add_argument("--train-frequency", type=int, default=1, help="env steps per gradient step")
    p.add_argument("--hidden", type=int, nargs="+", default=[64, 64], help="hidden layer sizes")
    p.add_argument("--basis", choices=["none", "chebyshev"], default="none",
                   help="none: MLP on the raw state; chebyshev: Ch-DQN")
    p.add_argument("--degree", type=int, default=4, help="Chebyshev degree N")
    p.add_argument("--cheb", type=int, default=None,
                   help="shorthand for --basis chebyshev --degree N (the cross-check's flag)")
    p.add_argument("--low", type=float, nargs="+", default=CARTPOLE_LOW, help="normaliser low")
    p.add_argument("--high", type=float, nargs="+", default=CARTPOLE_HIGH, help="normaliser high")
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads")
    p.add_argument("--print-every", type=int, default=0, help="print progress every N steps")
    args = p.parse_args(argv)
    if args.cheb is not None:
        args.basis, args.degree = "chebyshev", args.cheb
    return args


class CartPoleV1:
    """Gymnasium 1.4.0's CartPole-v1 (gymnasium/envs/classic_control/cartpole.py) as
    gymnasium.make builds it (TimeLimit of 500 steps), in numpy, for machines without Gymnasium.

    Same expressions in the same order as the source (np.square(v) is v * v; cos and sin of the
    float64 angle as libm computes them, which is what the recorded trajectories hold), the
    state in float64 and the observation its float32, reward 1 on every step including the
    terminating one, termination strict on the float64 state, truncation independent of it.
    Seeding as Gymnasium's: reset(seed=s) draws from np.random.default_rng(s)
    (= seeding.np_random(s)), later resets continue that generator.
    """

    gravity = 9.8
    masscart = 1.0
    masspole = 0.1
    total_mass = masspole + masscart
    length = 0.5  # half the pole's length
    polemass_length = masspole * length
    force_mag = 10.0
    tau = 0.02
    theta_threshold_radians = 12 * 2 * math.pi / 360
    x_threshold = 2.4
    max_episode_steps = 500

    class _Discrete:
        def __init__(self, n):
            self.n = n
            self.np_random = np.random.default_rng()

        def seed(self, seed):
            self.np_random = np.random.default_rng(seed)

        def sample(self):
            return self.np_random.integers(self.n)

    def __init__(self):
        self.action_space = self._Discrete(2)
        self.np_random = np.random.default_rng()
        self.state = None
        self.steps_beyond_terminated = None
        self.elapsed_steps = 0

    def reset(self, seed=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self.state = self.np_random.uniform(low=-0.05, high=0.05, size=(4,))
        self.steps_beyond_terminated = None
        self.elapsed_steps = 0
        return np.array(self.state, dtype=np.float32), {}

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = self.force_mag if action == 1 else -self.force_mag
        costheta = math.cos(theta)
        sintheta = math.sin(theta)
        temp = (force + self.polemass_length * (theta_dot * theta_dot) * sintheta) / self.total_mass
        thetaacc = (self.gravity * sintheta - costheta * temp) / (
            self.length * (4.0 / 3.0 - self.masspole * (costheta * costheta) / self.total_mass))
        xacc = temp - self.polemass_length * thetaacc * costheta / self.total_mass
        x = x + self.tau * x_dot  # explicit Euler: positions advance with the old velocities
        x_dot = x_dot + self.tau * xacc
        theta = theta + self.tau * theta_dot
        theta_dot = theta_dot + self.tau * thetaacc
        self.state = np.array((x, x_dot, theta, theta_dot), dtype=np.float64)
        terminated = bool(x < -self.x_threshold or x > self.x_threshold
                          or theta < -self.theta_threshold_radians
                          or theta > self.theta_threshold_radians)
        if not terminated:
            reward = 1.0
        elif self.steps_beyond_terminated is None:
            self.steps_beyond_terminated = 0
            reward = 1.0
        else:  # stepping after termination: Gymnasium warns and gives 0
            self.steps_beyond_terminated += 1
            reward = 0.0
        self.elapsed_steps += 1  # TimeLimit
        truncated = self.elapsed_steps >= self.max_episode_steps
        return np.array(self.state, dtype=np.float32), reward, terminated, truncated, {}

    def close(self):
        pass


def make_env(env_id, backend):
    """(env, description): Gymnasium's env when available (or asked for), else the port."""
    if backend in ("auto", "gymnasium"):
        try:
            import gymnasium as gym
        except ImportError:
            if backend == "gymnasium":
                raise
        else:
            return gym.make(env_id), f"gymnasium {gym.__version__}"
    if env_id != "CartPole-v1":
        raise SystemExit(f"dqn_reference.py: without Gymnasium only CartPole-v1 runs, not {env_id}")
    return CartPoleV1(), "numpy port of Gymnasium 1.4.0 CartPole-v1"


class ChebyshevFeatures(nn.Module):
    """chdqn's InputNormalizer followed by its ChebyshevLayer (src/nets/features.cpp)."""

    def __init__(self, low, high, degree):
        super().__init__()
        low64, high64 = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        scale64 = 2.0 / (high64 - low64)
        offset64 = -1.0 - low64 * scale64
        self.register_buffer("scale", torch.tensor(scale64, dtype=torch.float32))
        self.register_buffer("offset", torch.tensor(offset64, dtype=torch.float32))
        self.degree = degree
        self.out_dim = len(low) * (degree + 1)

    def forward(self, s):
        z = torch.clamp(s * self.scale + self.offset, -1.0, 1.0)
        t = [torch.ones_like(z)]
        if self.degree >= 1:
            t.append(z)
        two_z = 2 * z
        for _ in range(2, self.degree + 1):
            t.append(two_z * t[-1] - t[-2])
        return torch.stack(t, dim=-1).flatten(start_dim=-2)


class QNetwork(nn.Module):
    def __init__(self, obs_dim, n_actions, hidden, basis, degree, low, high):
        super().__init__()
        layers = []
        in_dim = obs_dim
        if basis == "chebyshev":
            if len(low) != obs_dim or len(high) != obs_dim:
                raise SystemExit(f"dqn_reference.py: --low/--high need {obs_dim} values each")
            features = ChebyshevFeatures(low, high, degree)
            layers.append(features)
            in_dim = features.out_dim
        for h in hidden:
            layers += [nn.Linear(in_dim, h), nn.ReLU()]
            in_dim = h
        layers.append(nn.Linear(in_dim, n_actions))
        self.network = nn.Sequential(*layers)

    def forward(self, x):
        return self.network(x)


def linear_schedule(start_e, end_e, duration, t):
    slope = (end_e - start_e) / duration
    return max(slope * t + start_e, end_e)


class ReplayBuffer:
    """Uniform replay with replacement, preallocated numpy rings (SB3's dtypes)."""

    def __init__(self, capacity, obs_dim):
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.actions = np.zeros((capacity, 1), dtype=np.int64)
        self.rewards = np.zeros((capacity,), dtype=np.float32)
        self.terminations = np.zeros((capacity,), dtype=np.float32)
        self.pos = 0
        self.size = 0

    def add(self, obs, next_obs, action, reward, terminated):
        self.obs[self.pos] = obs
        self.next_obs[self.pos] = next_obs
        self.actions[self.pos] = action
        self.rewards[self.pos] = reward
        self.terminations[self.pos] = terminated
        self.pos = (self.pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size):
        idx = np.random.randint(0, self.size, size=batch_size)
        return (torch.from_numpy(self.obs[idx]), torch.from_numpy(self.actions[idx]),
                torch.from_numpy(self.next_obs[idx]), torch.from_numpy(self.terminations[idx]),
                torch.from_numpy(self.rewards[idx]))


def main(argv=None):
    args = parse_args(argv)
    torch.set_num_threads(args.threads)

    # Seeding, as CleanRL does.
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)

    env, env_name = make_env(args.env_id, args.env_backend)
    env.action_space.seed(args.seed)
    obs_dim = 4 if isinstance(env, CartPoleV1) else int(np.prod(env.observation_space.shape))
    n_actions = int(env.action_space.n)

    def network():
        return QNetwork(obs_dim, n_actions, args.hidden, args.basis, args.degree, args.low,
                        args.high)

    q_network = network()
    optimizer = optim.Adam(q_network.parameters(), lr=args.learning_rate)
    target_network = network()
    target_network.load_state_dict(q_network.state_dict())

    rb = ReplayBuffer(args.buffer_size, obs_dim)
    returns, lengths = [], []
    episode_return, episode_length = 0.0, 0
    n_updates = 0
    start_time = time.time()

    obs, _ = env.reset(seed=args.seed)
    for global_step in range(args.total_timesteps):
        # Act: epsilon-greedy.
        epsilon = linear_schedule(args.start_e, args.end_e,
                                  args.exploration_fraction * args.total_timesteps, global_step)
        if random.random() < epsilon:
            action = int(env.action_space.sample())
        else:
            with torch.no_grad():
                q_values = q_network(torch.from_numpy(obs).unsqueeze(0))
            action = int(torch.argmax(q_values, dim=1).item())

        # Step; store (s, a, r, s', terminated): truncation is not termination.
        next_obs, reward, terminated, truncated, _ = env.step(action)
        episode_return += float(reward)
        episode_length += 1
        rb.add(obs, next_obs, action, reward, terminated)
        if terminated or truncated:
            returns.append(episode_return)
            lengths.append(episode_length)
            episode_return, episode_length = 0.0, 0
            obs, _ = env.reset()
        else:
            obs = next_obs

        # Learn (t = transitions stored so far; chdqn's counting).
        t = global_step + 1
        if t >= args.learning_starts and t % args.train_frequency == 0:
            b_obs, b_actions, b_next_obs, b_terminations, b_rewards = rb.sample(args.batch_size)
            with torch.no_grad():
                target_max, _ = target_network(b_next_obs).max(dim=1)
                td_target = b_rewards + args.gamma * target_max * (1 - b_terminations)
            old_val = q_network(b_obs).gather(1, b_actions).squeeze(1)
            loss = F.mse_loss(td_target, old_val)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            n_updates += 1
        if t % args.target_network_frequency == 0:
            target_network.load_state_dict(q_network.state_dict())

        if args.print_every and t % args.print_every == 0:
            recent = np.mean(returns[-20:]) if returns else float("nan")
            print(f"step={t} SPS={t / (time.time() - start_time):.0f} episodes={len(returns)} "
                  f"mean_return_last20={recent:.1f} epsilon={epsilon:.3f}", flush=True)

    elapsed = time.time() - start_time
    env.close()
    net = "mlp" if args.basis == "none" else f"chebyshev N={args.degree}"
    print(f"config: env={args.env_id} ({env_name}) net={net} hidden={args.hidden} "
          f"steps={args.total_timesteps} train_frequency={args.train_frequency} "
          f"batch={args.batch_size} lr={args.learning_rate} buffer={args.buffer_size} "
          f"target_every={args.target_network_frequency} learning_starts={args.learning_starts} "
          f"seed={args.seed} threads={torch.get_num_threads()} torch={torch.__version__}")
    print(f"SPS: {args.total_timesteps / elapsed:.1f}  (wall {elapsed:.2f} s, "
          f"gradient updates {n_updates})")
    r = np.array(returns if returns else [np.nan])
    print(f"episodes: {len(returns)}  return mean={np.nanmean(r):.2f} max={np.nanmax(r):.1f} "
          f"mean of the last 20={np.mean(r[-20:]):.2f}")


if __name__ == "__main__":
    main()
