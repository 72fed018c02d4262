"""The course MDPs and the envs sampled from them: definitions, specs, and agreement between
sampled returns and the planners' utilities under both reward conventions."""

import gymnasium as gym
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from torchrl.envs.utils import check_env_specs

from deeprl.envs import make_env, make_mdp
from deeprl.envs.course import (
    COURSE_MDPS,
    FIVE_STATE_POLICY,
    chain,
    five_state,
    recycling_robot,
)
from deeprl.envs.mdp import tabular_mdp
from deeprl.envs.tabular_env import GYM_IDS, TabularGymEnv
from deeprl.tabular import policy_evaluation, value_iteration

COURSE_ENVS = sorted(COURSE_MDPS)


@pytest.mark.parametrize("name", COURSE_ENVS)
def test_every_course_env_passes_torchrl_check_env_specs(name):
    env = make_env(name, num_envs=3, seed=0)
    check_env_specs(env)
    td = env.reset()
    S = env.base_env.mdp.num_states
    assert td["observation"].shape == (3, S) and torch.equal(td["observation"].argmax(-1), td["state"])


@pytest.mark.parametrize("name", COURSE_ENVS)
def test_every_gymnasium_env_passes_check_env(name):
    env = gym.make(GYM_IDS[name][0])
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    env.close()


def test_gymnasium_import_matches_the_source_tables():
    lake = make_mdp("frozenlake")
    raw = gym.make("FrozenLake-v1").unwrapped
    for s in (0, 6, 14):
        for a in range(4):
            for prob, s_next, reward, _ in raw.P[s][a]:
                assert lake.P[s, a, s_next] >= prob - 1e-12
                assert lake.R[s, a, s_next] == reward
    assert lake.terminal.sum() == 5  # 4 holes + the goal
    assert lake.states[0] == (1, 4) and lake.states[15] == (4, 1)  # (column, row), row 1 at the bottom
    cliff = make_mdp("cliffwalking")
    assert cliff.num_states == 48 and cliff.terminal.nonzero().squeeze().item() == 47
    stepping_into_cliff = cliff.R[36, cliff.action_index("right"), 36]
    assert stepping_into_cliff == -100 and cliff.P[36, cliff.action_index("right"), 36] == 1.0
    taxi = make_mdp("taxi")
    assert (taxi.num_states, taxi.num_actions, int(taxi.terminal.sum())) == (500, 6, 4)


def test_chain_five_state_and_recycling_definitions():
    c = chain()
    assert c.states == ("A", "B", "C") and c.terminal.tolist() == [False, False, True]
    assert c.R[c.state_index("B"), c.action_index("right"), c.state_index("C")] == 10.0
    m = five_state()
    C, east = m.state_index("C"), m.action_index("east")
    assert m.P[C, east, m.state_index("D")] == 0.75 and m.P[C, east, m.state_index("A")] == 0.25
    # the deck's policy (gamma = 1): V(B) = V(E) = -1 + V(C), V(C) = -1 + 0.75 * 10 + 0.25 * -10
    policy = torch.tensor([m.action_index(FIVE_STATE_POLICY[s]) for s in m.states])
    U = policy_evaluation(m, policy, 1.0)
    assert U[[m.state_index(s) for s in "ABCDE"]].tolist() == pytest.approx([-10, 3, 4, 10, 3])
    r = recycling_robot(alpha=0.8, beta=0.4, r_search=2.0, r_wait=1.0)
    high, low = r.state_index("high"), r.state_index("low")
    search = r.action_index("search")
    assert r.P[low, search, high] == pytest.approx(0.6) and r.R[low, search, high] == -3.0
    assert not r.terminal.any()


def test_the_five_state_mdp_offers_exit_alone_in_its_exit_states_and_the_policy_says_exit(tmp_path):
    """INFOB2KI's episodes: "D, exit, +10", "A, exit, -10"; the moves elsewhere. The printed policy
    said "north" at A and D (every action exited there, and a tie picks the first)."""
    import deeprl

    m = five_state()
    exit_ = m.action_index("exit")
    assert [m.available[m.state_index(s)].nonzero().flatten().tolist() for s in "AD"] == [[exit_], [exit_]]
    assert not m.available[[m.state_index(s) for s in "BCE"], exit_].any()
    summary = deeprl.learn("value_iteration", "five_state", run_dir=tmp_path / "run", overrides=["logger=none"])
    assert summary["policy"] == {s: a for s, a in FIVE_STATE_POLICY.items() if s != "x"}  # the deck's policy


def test_the_recycling_robot_offers_the_decks_action_sets():
    """INFOB2KI, slide 13: A(high) = {search, wait}, A(low) = {search, wait, recharge}. No planner,
    tabular learner or random policy recharges a full battery."""
    from deeprl.algos.passive import UniformRandom
    from deeprl.tabular import Explorer, policy_iteration, td_control, value_iteration

    r = recycling_robot()
    high, low, recharge = r.state_index("high"), r.state_index("low"), r.action_index("recharge")
    assert r.available.tolist() == [[True, True, False], [True, True, True]]
    assert r.uniform_policy()[high].tolist() == [0.5, 0.5, 0.0] and r.uniform_policy()[low].tolist() == [1 / 3] * 3
    U = torch.zeros(2, dtype=torch.float64)
    assert r.q_backup(U, 0.9)[high, recharge] == -torch.inf  # worth nothing to a max
    for planned in (value_iteration(r, 0.9)[1], policy_iteration(r, 0.9)[1]):
        assert planned[high] != recharge
    env = make_env("recycling", num_envs=32, seed=0)
    for method in ("qlearning", "expected_sarsa"):
        state = td_control(env, method, 5_000, gamma=0.9, explorer=Explorer(eps_start=0.5), seed=0)
        assert state["N"][high, recharge] == 0 and state["N"][low, recharge] > 0
        assert torch.isfinite(state["Q"][low]).all() and state["Q"][high, recharge] == -torch.inf
    drawn = UniformRandom(r.uniform_policy(), torch.Generator().manual_seed(0))(torch.zeros(10_000, dtype=torch.long))
    assert set(drawn.tolist()) == {0, 1}
    with pytest.raises(ValueError, match="allows no action"):
        tabular_mdp(["a", "b"], ["x"], [[[0.0, 1.0]], [[0.0, 1.0]]], [0.0, 0.0], allowed=[[False], [True]])


def _discounted_returns(rollout, gamma):
    """Discounted return of each copy's first episode (rewards after the first done are dropped)."""
    reward = rollout["next", "reward"].squeeze(-1).double()
    done = rollout["next", "done"].squeeze(-1)
    before = (done.cumsum(-1) - done.long()) == 0
    assert done.any(-1).all(), "every copy should finish its first episode"
    discount = gamma ** torch.arange(reward.shape[1], dtype=torch.float64)
    return (reward * before * discount).sum(-1)


@pytest.mark.parametrize(
    "name, params, gamma",
    [
        ("gridworld", {}, 0.9),                            # R(s) on states (exit step)
        ("gridworld", {"living_reward": 0.0}, 1.0),       # undiscounted
        ("five_state", {}, 1.0),                           # R(s, a, s') on transitions
        ("frozenlake", {}, 0.95),
    ],
)
def test_sampled_returns_agree_with_the_planners_utilities(name, params, gamma):
    from deeprl.tabular.runs import table_policy

    mdp = make_mdp(name, **params)
    U, policy = value_iteration(mdp, gamma)
    env = make_env(name, num_envs=4000, seed=0, max_episode_steps=1000, **params)
    rollout = env.rollout(1000, table_policy(policy), break_when_any_done=False, break_when_all_done=True)
    G = _discounted_returns(rollout, gamma)
    expected = float((mdp.start * U).sum())
    stderr = G.std().item() / len(G) ** 0.5
    assert abs(G.mean().item() - expected) < 4 * stderr + 1e-9, (G.mean().item(), expected, stderr)


def test_sampled_transitions_follow_P():
    """From (3,1), Up: 0.8 to (3,2), 0.1 to (2,1), 0.1 to (4,1) (the decks' ADP counts example)."""
    mdp = make_mdp("gridworld")
    env = make_env("gridworld", num_envs=20000, seed=1)
    td = env.reset()
    env.base_env.state[:] = mdp.state_index((3, 1))
    td["action"] = torch.full((20000,), mdp.action_index("up"))
    landed = env.step(td)["next", "state"]
    freq = torch.bincount(landed, minlength=mdp.num_states).double() / 20000
    for cell, p in (((3, 2), 0.8), ((2, 1), 0.1), ((4, 1), 0.1)):
        assert freq[mdp.state_index(cell)].item() == pytest.approx(p, abs=0.015)


def test_state_convention_exits_from_the_terminal_with_its_reward():
    mdp = make_mdp("gridworld", noise=0.0)
    env = make_env("gridworld", num_envs=1, seed=0, noise=0.0)
    td = env.reset()
    env.base_env.state[:] = mdp.state_index((3, 3))
    td["action"] = torch.tensor([mdp.action_index("right")])
    step = env.step(td)["next"]
    assert step["state"].item() == mdp.state_index((4, 3)) and step["reward"].item() == pytest.approx(-0.04)
    assert not step["terminated"].item()
    td = step.exclude("reward", "done", "terminated", "truncated")  # now in the terminal (4,3)
    td["action"] = torch.tensor([0])
    exit_step = env.step(td)["next"]
    assert exit_step["reward"].item() == 1.0 and exit_step["terminated"].item()


def test_time_limit_truncates_and_never_terminates():
    env = make_env("recycling", num_envs=2, seed=0, max_episode_steps=7)
    rollout = env.rollout(14, break_when_any_done=False)
    truncated = rollout["next", "truncated"].squeeze(-1)
    assert truncated[:, 6].all() and truncated[:, 13].all() and truncated.sum() == 4
    assert not rollout["next", "terminated"].any()


def test_batched_env_is_seeded_and_the_gym_env_shares_its_sampler():
    def run(seed):
        env = make_env("frozenlake", num_envs=8, seed=seed)
        torch.manual_seed(0)
        return env.rollout(30, break_when_any_done=False)["next", "state"]

    assert torch.equal(run(5), run(5)) and not torch.equal(run(5), run(6))
    # the deterministic lake: the Gymnasium face and the batched face walk the same path
    actions = [2, 2, 1, 1, 1, 2]  # right right down down down right -> the goal
    gym_env = TabularGymEnv(course="frozenlake", is_slippery=False)
    gym_env.reset(seed=0)
    env = make_env("frozenlake", num_envs=1, seed=0, is_slippery=False)
    td = env.reset()
    for a in actions:
        s, r, terminated, truncated, _ = gym_env.step(a)
        td["action"] = torch.tensor([a])
        out = env.step(td)
        td = out["next"].exclude("reward", "done", "terminated", "truncated")
        assert (out["next", "state"].item(), out["next", "reward"].item(), out["next", "terminated"].item()) == (s, r, terminated)
    assert r == 1.0 and terminated


def test_bad_gridworld_parameters_and_names():
    with pytest.raises(ValueError, match=r"noise: expected a probability in \[0, 1\], got 1.5"):
        make_mdp("gridworld", noise=1.5)
    with pytest.raises(KeyError, match="unknown action 'jump'"):
        make_mdp("gridworld").action_index("jump")
    with pytest.raises(ValueError, match="start: expected a cell"):
        make_mdp("gridworld", start=(2, 2))


def test_the_registry_answers_without_torch_and_each_entry_names_what_its_family_builds():
    import subprocess
    import sys

    from deeprl.config import CONFIG_DIR
    from deeprl.config.envs import ENVS
    from deeprl.envs.minatar import GridGame

    probe = "import sys, deeprl.config.envs as e; print(len(e.ENVS)); assert 'torch' not in sys.modules"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0 and int(done.stdout) == len(ENVS), done.stderr
    for name, entry in ENVS.items():
        built = entry.load()
        if entry.family == "course":  # an MDP builder with its YAML keys
            assert entry.keys is None and (CONFIG_DIR / "env" / f"{name}.yaml").is_file() and callable(built), name
        elif entry.family == "pixel":
            assert isinstance(built, type) and issubclass(built, GridGame), name
        else:
            assert entry.family == "vector" and entry.keys is not None and callable(built), name
        assert entry.frames is None or callable(entry.load("frames")), name


def test_the_config_knows_every_env_s_kind_of_actions():
    """Validation refuses an algorithm an env's actions do not fit from ``action_kind``, without building
    the env: here each env is built once and its action spec says the same."""
    import importlib.util

    from deeprl.config.envs import action_kind
    from deeprl.envs import ENVS, make_env

    for name in ENVS:
        if (name == "atari" and importlib.util.find_spec("ale_py") is None) or (
                name == "mujoco" and importlib.util.find_spec("mujoco") is None):
            continue  # an extra this install lacks
        if action_kind(name) is None:  # env=gym: any env's, read off its spaces as it is built (tests/test_gym_envs.py)
            assert name == "gym"
            continue
        env = make_env(name, 1, seed=0)
        assert env.action_spec_unbatched.domain == action_kind(name), name
        env.close()
    assert action_kind("no_such_env") is None  # an env deeprl does not ship: the algorithm's build decides
