"""The sweep ETA (scripts/sweep_eta.awk) on run folders with known paces and lengths."""

import os
import subprocess

import pytest

AWK = os.path.join(os.path.dirname(__file__), "..", "sweep_eta.awk")
HEADER = "episode,env_steps,return,shaped_return,length,epsilon,mean_loss,mean_q,clamp_fraction,wall_s\n"


def run_folder(root, name, episodes, length, seconds_per_step, status=None):
    """A run folder whose curve.csv has `episodes` episodes of `length` steps each."""
    d = os.path.join(root, name)
    os.makedirs(d)
    with open(os.path.join(d, "curve.csv"), "w") as f:
        f.write(HEADER)
        for e in range(1, episodes + 1):
            steps = e * length
            f.write(f"{e},{steps},{length},{length},{length},0.05,0.1,1.0,0,{steps * seconds_per_step:.3f}\n")
    if status:
        with open(os.path.join(d, "summary.json"), "w") as f:
            f.write(f'{{\n  "status": "{status}"\n}}\n')
    return d


def plan_line(env, est_steps, budget_episodes, dirs):
    return f"{env}/m\tpending\t{env}\tm\t0\t{est_steps}\tjob.yaml\t{','.join(dirs)}\t{budget_episodes}"


def eta(lines, slots):
    out = subprocess.run(["awk", "-F", "\t", "-v", f"slots={slots}", "-f", AWK],
                         input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_eta_follows_pace_and_recent_length(tmp_path):
    root = str(tmp_path)
    done = run_folder(root, "a", 20, 100, 0.01, status="completed")
    # 10 of 20 episodes done at 100 steps each, 0.01 s per step: 10 more episodes, 10 s.
    half = run_folder(root, "b", 10, 100, 0.01)
    started = plan_line("cartpole", 10000, 20, [done, half])
    assert eta([started], 1) == "10"
    # A job not started yet: its est_steps scaled by the started runs' projected/est ratio
    # (2000 / 10000) at their pace: 4000 * 0.2 * 0.01 = 8 s.
    pending = plan_line("cartpole", 4000, 20, [os.path.join(root, "never")])
    assert eta([started, pending], 1) == "18"
    # Two slots: the longest job bounds it.
    assert eta([started, pending], 2) == "10"


def test_eta_unknown_until_a_run_has_a_pace_and_zero_when_all_finished(tmp_path):
    root = str(tmp_path)
    assert eta([plan_line("acrobot", 1000, 0, [os.path.join(root, "x")])], 2) == "?"
    done = run_folder(root, "d", 5, 10, 0.01, status="completed")
    assert eta([plan_line("acrobot", 1000, 0, [done])], 2) == "0"
    assert eta([plan_line("acrobot", 1000, 0, [done, os.path.join(root, "y")])], 2) == "?"
    # A step budget: the remaining steps at the run's pace, capped episodes do not matter.
    running = run_folder(root, "r", 5, 100, 0.02)   # 500 of 1000 steps, 0.02 s each
    assert eta([plan_line("acrobot", 1000, 0, [done, running])], 2) == "10"


@pytest.mark.parametrize("length", [50, 400])
def test_eta_uses_the_recent_episode_length(tmp_path, length):
    root = str(tmp_path)
    d = run_folder(root, "grow", 10, 10, 0.01)       # 10 short episodes: 100 steps
    with open(os.path.join(d, "curve.csv"), "a") as f:  # then 20 episodes of `length`
        steps = 100
        for e in range(11, 31):
            steps += length
            f.write(f"{e},{steps},{length},{length},{length},0.05,0.1,1.0,0,{steps * 0.01:.3f}\n")
    # 70 episodes left at `length` steps, 0.01 s per step, capped at est_steps = 100,000.
    assert eta([plan_line("cartpole", 100000, 100, [d])], 1) == str(int(70 * length * 0.01))
