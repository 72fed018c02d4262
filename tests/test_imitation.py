"""Imitation (*Module 4*, 4.7): behaviour cloning and DAgger, the demonstrations' format, and from
the CLI, cloning a finished run's recorded episodes."""

import math

import pytest
import torch
from conftest import read_summary, run_cli, scalars
from tensordict import TensorDict

from deeprl.algos.experts import load_demonstrations, record, save_demonstrations
from deeprl.algos.imitation import Mixture, action_index, cross_entropy_fit
from deeprl.config import ConfigError
from deeprl.envs import make_env, make_mdp
from deeprl.tabular import value_iteration
from deeprl.tabular.runs import table_policy


def test_the_fit_minimises_the_cross_entropy_of_the_experts_actions():
    """Zero weights: pi is uniform over 3 actions and L = log 3. After the fit, the clone picks the
    labelled action in every state, and L is near 0."""
    observations = torch.eye(4)
    actions = torch.tensor([2, 0, 1, 2])
    net = torch.nn.Linear(4, 3, bias=False)
    torch.nn.init.zeros_(net.weight)
    before = -torch.log_softmax(net(observations), -1).gather(-1, actions[:, None]).mean()
    assert before.item() == pytest.approx(math.log(3))
    loss, accuracy = cross_entropy_fit(net, torch.optim.Adam(net.parameters(), lr=0.1), observations, actions, 300, 4,
                                       torch.Generator().manual_seed(0))
    assert accuracy == 1.0 and loss < 0.05 and torch.equal(net(observations).argmax(-1), actions)
    assert action_index(torch.tensor([[0, 1], [1, 0]])).tolist() == [1, 0]  # one-hot actions as indices


def _expert_and_clone(mdp):
    expert = table_policy(value_iteration(mdp, 0.9)[1])
    clone = table_policy(torch.full((mdp.num_states,), mdp.action_index("down")))  # always "down"
    return expert, clone


def test_the_mixture_acts_as_the_expert_with_probability_beta_and_always_records_its_label():
    mdp = make_mdp("gridworld")
    expert, clone = _expert_and_clone(mdp)
    td = TensorDict({"state": torch.full((4000,), mdp.state_index((3, 3)))}, batch_size=[4000])
    right = mdp.action_index("right")
    assert value_iteration(mdp, 0.9)[1][mdp.state_index((3, 3))] == right  # the expert goes right at (3, 3)
    for beta in (0.0, 0.3, 1.0):
        out = Mixture(expert, clone, beta, torch.Generator().manual_seed(0))(td.clone())
        assert (out["expert_action"] == right).all()
        share = (out["action"] == right).double().mean().item()
        assert share == pytest.approx(beta, abs=0.03)


def test_demonstrations_keep_each_copys_first_episode_and_round_trip(tmp_path):
    mdp = make_mdp("chain")
    env = make_env("chain", num_envs=3, seed=0)
    expert = table_policy(value_iteration(mdp, 0.9)[1])
    demonstrations = record(env, expert, 100)
    # the expert goes right, right: two steps per episode, three episodes
    assert demonstrations.shape == (6,) and demonstrations["episode"].tolist() == [0, 0, 1, 1, 2, 2]
    assert demonstrations["next", "reward"].squeeze(-1).tolist() == [0.0, 10.0] * 3
    assert demonstrations["next", "terminated"].squeeze(-1).tolist() == [False, True] * 3
    back = load_demonstrations(save_demonstrations(demonstrations, tmp_path / "demos"))
    assert (back == demonstrations).all()
    (tmp_path / "foreign").mkdir()
    with pytest.raises(ConfigError, match=r"^algo.demonstrations: .*foreign was refused: no file digests"):
        load_demonstrations(tmp_path / "foreign")
    with pytest.raises(ConfigError, match=r"^algo.demonstrations: .*foreign is not a directory of tensors TensorDict"):
        load_demonstrations(tmp_path / "foreign", load_unverified=True)
    with pytest.raises(ConfigError, match=r"^algo.demonstrations: expected observations of shape \(4,\) \(this run's env\)"):
        load_demonstrations(tmp_path / "demos", make_env("cartpole", num_envs=1))


def test_the_expert_is_scored_on_the_clones_final_evaluation_episodes(tmp_path):
    """A clone of value iteration's policy that is optimal in every state scores exactly the expert's
    return: both play the same episodes (once the expert played later ones: 0.52 against 0.76)."""
    import deeprl

    summary = deeprl.learn("behaviour_cloning", "gridworld", run_dir=tmp_path / "run",
                           overrides=["algo.expert_episodes=200", "logger=none"])
    assert summary["optimal_action_fraction"] == 1.0
    assert summary["eval_return_mean"] == summary["expert_return_mean"] and len(summary["eval_returns"]) == 20


def test_dagger_refits_a_fresh_clone_each_iteration_with_algo_refit(tmp_path, monkeypatch):
    """Ross et al. train a new classifier on D each iteration: with algo.refit=true each fit starts from
    new weights and no optimizer moments, and still fits D (its accuracy on D)."""
    import deeprl
    from deeprl.algos.imitation import DAgger

    fresh = []
    start_afresh = DAgger.start_afresh

    def spy(self):
        before = [p.detach().clone() for p in self.net.parameters()]
        start_afresh(self)
        fresh.append(all(not torch.equal(a, b) for a, b in zip(before, self.net.parameters())) and not self.optimizer.state)

    monkeypatch.setattr(DAgger, "start_afresh", spy)
    deeprl.learn("dagger", "gridworld", run_dir=tmp_path / "run",
                 overrides=["algo.expert_episodes=2", "algo.refit=true", "algo.iterations=3", "algo.episodes=4",
                            "algo.updates=300", "logger=tensorboard"])
    assert fresh == [True] * 3
    from conftest import scalars

    accuracy = scalars(tmp_path / "run")["train/accuracy"]
    assert [step for step, _ in accuracy] == [0, 1, 2, 3] and min(value for _, value in accuracy) > 0.9, accuracy


@pytest.mark.slow
def test_cloning_an_optimal_expert_reaches_its_return_and_dagger_closes_the_gap_cloning_leaves(tmp_path):
    """With 200 expert episodes the clone has seen every state the expert can slip into, and its policy
    is optimal. With one, its own slips take it where it has no data; DAgger labels those states."""
    runs = {}
    for name, algo, episodes in (("many", "behaviour_cloning", 200), ("one", "behaviour_cloning", 1),
                                 ("dagger", "dagger", 1)):
        runs[name] = tmp_path / name
        proc = run_cli("deeprl.train", f"algo={algo}", "env=gridworld", f"algo.expert_episodes={episodes}",
                       f"hydra.run.dir={runs[name]}")
        assert proc.returncode == 0, proc.stderr
        assert "expert: mean return" in proc.stdout
    many, one, dagger = (read_summary(runs[n]) for n in ("many", "one", "dagger"))
    assert many["return_gap"] == 0.0 and many["optimal_action_fraction"] == 1.0
    assert one["return_gap"] > 0.05 and one["optimal_action_fraction"] < 0.8
    assert dagger["return_gap"] == 0.0 and dagger["dataset_size"] > one["dataset_size"]
    for optimal in (many, dagger):  # a clone that acts as the expert, scored on the expert's own episodes
        assert optimal["eval_return_mean"] == optimal["expert_return_mean"], optimal
    tags = scalars(runs["dagger"])
    assert [step for step, _ in tags["train/loss"]] == list(range(11))  # the first fit, then 10 iterations
    assert tags["train/expert_agreement"][-1][1] > tags["train/expert_agreement"][0][1]
    assert (runs["one"] / "demonstrations" / "meta.json").is_file() and (runs["dagger"] / "dataset").is_dir()


@pytest.mark.slow
def test_a_finished_runs_recorded_episodes_are_cloned_from_the_cli(tmp_path):
    expert = tmp_path / "ppo"
    proc = run_cli("deeprl.train", "algo=ppo", "env=cartpole", "total_frames=8192", "eval.video=false",
                   f"hydra.run.dir={expert}")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("deeprl.evaluate", str(expert), "--episodes", "10", "--record")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"demonstrations: {expert / 'demonstrations'} (10 episodes;")
    demonstrations = load_demonstrations(expert / "demonstrations")
    assert sorted(demonstrations["episode"].unique().tolist()) == list(range(10))
    assert demonstrations["action"].shape[-1] == 2  # CartPole takes one-hot actions
    clone = tmp_path / "bc"
    proc = run_cli("deeprl.train", "algo=behaviour_cloning", "env=cartpole", f"algo.expert={expert}",
                   f"algo.demonstrations={expert / 'demonstrations'}", "eval.video=false", f"hydra.run.dir={clone}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(clone)
    assert summary["dataset_size"] == demonstrations.shape[0]
    # the clone of a greedy policy plays as it does, up to the episodes it never saw
    assert summary["eval_return_mean"] >= 0.8 * summary["expert_return_mean"]
    proc = run_cli("deeprl.train", "algo=behaviour_cloning", "env=gridworld", f"algo.expert={expert}",
                   f"hydra.run.dir={tmp_path / 'wrong'}")
    assert proc.returncode == 2 and "algo.expert: expected a run on env=gridworld, got a run on env=cartpole" in proc.stderr
