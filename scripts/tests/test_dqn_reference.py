"""The Python speed reference (scripts/bench/dqn_reference.py): its numpy CartPole-v1 is
Gymnasium's step for step (the recorded trajectories in tests/data/gymnasium), its Ch-DQN input
is chdqn's normaliser and Chebyshev layer, and the training loop runs."""

import json
import os
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")

HERE = os.path.dirname(__file__)
sys.path.insert(0, os.path.join(HERE, "..", "bench"))
import dqn_reference as ref  # noqa: E402

DATA = os.path.join(HERE, "..", "..", "tests", "data", "gymnasium", "cartpole_v1.json")


@pytest.fixture(scope="module")
def recorded():
    with open(DATA) as f:
        return json.load(f)


def set_state(env, state, elapsed):
    env.state = np.array(state, dtype=np.float64)
    env.elapsed_steps = elapsed
    env.steps_beyond_terminated = None


def test_every_recorded_step_is_bit_exact(recorded):
    env = ref.CartPoleV1()
    n = 0
    for ep in recorded["episodes"]:
        for i, st in enumerate(ep["steps"]):
            set_state(env, st["s"], st["t"] - 1)
            obs, r, term, trunc, _ = env.step(st["a"])
            after = ep["steps"][i + 1]["s"] if i + 1 < len(ep["steps"]) else ep["final_state"]
            assert env.state.tolist() == after, (ep["id"], st["t"])
            assert obs.dtype == np.float32
            assert obs.astype(np.float64).tolist() == st["obs"], (ep["id"], st["t"])
            assert (r, term, trunc) == (st["r"], st["term"], st["trunc"]), (ep["id"], st["t"])
            n += 1
    assert n == 3730


def test_whole_episodes_open_loop(recorded):
    env = ref.CartPoleV1()
    for ep in recorded["episodes"]:
        set_state(env, ep["start_state"], 0)
        ret, term, trunc = 0.0, False, False
        for st in ep["steps"]:
            _, r, term, trunc, _ = env.step(st["a"])
            ret += r
        assert env.state.tolist() == ep["final_state"], ep["id"]
        assert (ret, term, trunc) == (ep["return"], ep["terminated"], ep["truncated"]), ep["id"]


def test_reset_is_gymnasiums_seeding():
    env = ref.CartPoleV1()
    obs, _ = env.reset(seed=7)
    expected = np.random.default_rng(7).uniform(-0.05, 0.05, size=4)
    assert env.state.tolist() == expected.tolist()
    assert obs.tolist() == expected.astype(np.float32).tolist()
    second, _ = env.reset()  # continues the same generator
    assert second.tolist() != obs.tolist()
    env.action_space.seed(3)
    assert [int(env.action_space.sample()) for _ in range(5)] == \
        np.random.default_rng(3).integers(2, size=5).tolist()


def test_chebyshev_features_are_chdqns():
    # The normaliser maps [low, high] to [-1, 1] and clamps; Phi is ordered T0..TN per dimension.
    f = ref.ChebyshevFeatures([-2.0, 0.0], [2.0, 10.0], 3)
    z = f(torch.tensor([[1.0, 2.5]]))  # normalised (0.5, -0.5)
    expected = torch.tensor([[1.0, 0.5, -0.5, -1.0, 1.0, -0.5, -0.5, 1.0]])
    assert torch.equal(z, expected)
    clamped = f(torch.tensor([[-4.0, 20.0]]))  # (-1, +1) after the clamp
    assert torch.equal(clamped, torch.tensor([[1.0, -1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0]]))
    assert f.out_dim == 8
    assert ref.ChebyshevFeatures([-1.0], [1.0], 0)(torch.tensor([[0.3]])).tolist() == [[1.0]]


def test_training_loop_runs(capsys):
    ref.main(["--total-timesteps", "400", "--learning-starts", "100", "--basis", "chebyshev",
              "--env-backend", "numpy"])
    out = capsys.readouterr().out
    assert "SPS:" in out and "gradient updates 301" in out  # t = 100..400
    ref.main(["--total-timesteps", "200", "--learning-starts", "100", "--cheb", "2",
              "--env-backend", "numpy"])
    assert "chebyshev N=2" in capsys.readouterr().out
