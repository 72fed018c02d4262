"""Recurrent PPO (``algo=recurrent_ppo``, deeprl/algos/recurrent_ppo.py, deeprl/nets/recurrent.py) and the memory env: the hidden
states travel through collection and are replayed exactly in the update; minibatches are whole env
copies; a memoryless policy cannot do better than chance on the memory task, a recurrent one solves it."""

from __future__ import annotations

import pytest
import torch
from conftest import read_summary, run_cli, tiny_with
from torch import nn
from torchrl.collectors import Collector

from deeprl.envs import make_env


def _agent(*overrides, kind="lstm"):
    from deeprl.algos import catalogue
    from deeprl.algos.recurrent_ppo import RecurrentPPO
    from deeprl.config.composition import compose

    cfg = compose(["algo=recurrent_ppo", "env=cartpole", "env.velocities=false", "env.num_envs=4", f"algo.recurrent={kind}",
                   "algo.recurrent_size=16", "algo.frames_per_batch=128", "algo.minibatch_size=64",
                   "env.max_episode_steps=12", *overrides], catalogue())
    env, eval_env = RecurrentPPO.make_envs(cfg)
    return RecurrentPPO(cfg, env), env, eval_env


def _batches(agent, env, n=2):
    collector = Collector(env, agent.collection_policy(), frames_per_batch=128, total_frames=128 * n)
    return list(collector)


@pytest.mark.parametrize("kind", ["lstm", "gru"])
def test_the_update_replays_each_copys_sequence_as_it_was_collected(kind):
    """Recurrent mode over a batch [copies, time], from the hidden state collected at its first step and
    restarting at every is_init, gives the values and log-probabilities the step-by-step collection gave:
    across episode starts (12-step episodes in 32-step rollouts) and from a non-zero state (the second batch)."""
    from deeprl.nets.recurrent import sequence_dist, sequence_values

    agent, env, _ = _agent(kind=kind)
    first, second = _batches(agent, env)
    assert first["is_init"][:, 0].all() and first["actor_h"][:, 0].abs().sum() == 0  # zeros at the first reset
    assert second["actor_h"][:, 0].abs().sum() > 0 and second["is_init"][:, 1:].any()  # carried over; episodes restart
    for data in (first, second):
        with torch.no_grad():
            torch.testing.assert_close(sequence_values(agent.critic, data), data["state_value"])
            log_prob = sequence_dist(agent.actor, data).log_prob(data["action"])
        torch.testing.assert_close(log_prob, data["action_log_prob"])
    # an episode's start is a fresh state: zeroing every collected hidden state there changes nothing
    data = second.clone()
    data["actor_h"] = data["actor_h"] * ~data["is_init"].unsqueeze(-1)
    with torch.no_grad():
        torch.testing.assert_close(sequence_dist(agent.actor, data).log_prob(data["action"]), second["action_log_prob"])


def test_the_next_states_value_continues_the_episodes_history():
    """V(s_t+1) is the next step's V where the episode goes on, and the critic's next step from its own
    history where it ended (not the reset state's)."""
    from deeprl.nets.recurrent import next_values, sequence_values

    agent, env, _ = _agent()
    data = _batches(agent, env, 1)[0]
    with torch.no_grad():
        value, next_value = sequence_values(agent.critic, data), next_values(agent.critic, data)
    goes_on = ~data["next", "done"][:, :-1]
    torch.testing.assert_close(next_value[:, :-1][goes_on], value[:, 1:][goes_on])
    ended = data["next", "done"][:, :-1]
    assert (next_value[:, :-1][ended] - value[:, 1:][ended]).abs().min() > 0  # the reset state's value is another


def test_minibatches_are_whole_env_copies_in_time_order():
    from deeprl.loops.on_policy import epochs_of_updates

    agent, env, _ = _agent("algo.epochs=3")
    data = _batches(agent, env, 1)[0]
    seen = []

    def update(batch):
        seen.append(batch)
        return {}

    epochs_of_updates(agent, update, data, None, "cpu")
    assert len(seen) == 3 * 2 and all(batch.shape == (2, 32) for batch in seen)
    # each row is one copy's whole rollout, step for step, and each epoch's two minibatches cover the four copies
    copies = [[next(i for i in range(4) if torch.equal(row, data["observation"][i])) for row in batch["observation"]]
              for batch in seen]
    assert all(sorted(a + b) == [0, 1, 2, 3] for a, b in zip(copies[::2], copies[1::2]))


def test_a_recurrent_update_learns_through_time():
    """The policy's loss reaches the LSTM's weights through the sequence (backpropagation through time)."""
    agent, env, _ = _agent()
    data = _batches(agent, env, 1)[0]
    agent.advantages(data)
    lstm = next(m for m in agent.actor.modules() if isinstance(m, nn.LSTM))
    before = [p.detach().clone() for p in lstm.parameters()]
    scalars = agent.update(data[:2])
    assert torch.isfinite(scalars["loss/policy"]) and scalars["train/grad_norm"] > 0
    assert all(not torch.equal(b, p) for b, p in zip(before, lstm.parameters()))


def test_a_custom_network_is_the_head_after_the_recurrent_layer():
    seen = []

    class Head(nn.Module):
        def __init__(self, obs_shape, num_outputs):
            super().__init__()
            seen.append(tuple(obs_shape))
            self.layer = nn.Linear(obs_shape[0], num_outputs)

        def forward(self, x):
            return self.layer(x)

    from deeprl.algos import catalogue
    from deeprl.algos.recurrent_ppo import RecurrentPPO
    from deeprl.config.composition import compose

    cfg = compose(["algo=recurrent_ppo", "env=memory", "algo.recurrent=gru", "algo.recurrent_size=24"], catalogue())
    env, _ = RecurrentPPO.make_envs(cfg)
    agent = RecurrentPPO(cfg, env, network={"actor": Head, "critic": Head})
    assert seen == [(24,), (24,)]
    assert any(isinstance(m, nn.GRU) for m in agent.actor.modules())
    assert any(isinstance(m, nn.GRU) for m in agent.critic.modules())


def test_the_memory_task_hides_the_cue_when_the_choice_is_due():
    """Rewards by hand, episodes of delay + 1 steps, and the choice's observation the same whatever the cue:
    any policy of the observation alone names the cue half the time (expected return 0)."""
    from torchrl.envs.utils import check_env_specs

    env = make_env("memory", 64, seed=3, delay=3)
    check_env_specs(env)
    rollout = env.rollout(4, break_when_any_done=False)  # right every time
    cue = rollout["observation"][:, 0, :2].argmax(-1)
    assert rollout["observation"][:, 0, :2].sum(-1).eq(1).all() and (cue == 0).any() and (cue == 1).any()
    assert rollout["observation"][:, 1:3].abs().sum() == 0  # the delay shows nothing
    torch.testing.assert_close(rollout["observation"][:, 3], torch.tensor([0.0, 0.0, 1.0]).expand(64, 3))
    reward = rollout["next", "reward"].squeeze(-1)
    action = rollout["action"][:, 3].argmax(-1)
    torch.testing.assert_close(reward[:, 3], torch.where(action == cue, 1.0, -1.0))
    assert reward[:, :3].abs().sum() == 0
    terminated = rollout["next", "terminated"].squeeze(-1)
    assert terminated[:, 3].all() and not terminated[:, :3].any() and not rollout["next", "truncated"].any()


def test_recurrent_ppo_trains_evaluates_and_resumes_from_the_cli(tmp_path):
    run = tmp_path / "run"
    common = ["algo=recurrent_ppo", "env=memory", "env.delay=2", "algo.recurrent=gru", "algo.recurrent_size=8",
              "algo.frames_per_batch=96", "algo.minibatch_size=24", "eval.episodes=4", "eval.interval_frames=192",
              "checkpoint.interval_frames=192", "eval.video=false", f"hydra.run.dir={run}"]
    proc = run_cli("deeprl.train", *common, "total_frames=192")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("deeprl.train", *common, "total_frames=384", f"resume={run}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["frames"] == 384
    proc = run_cli("deeprl.evaluate", str(run), "--episodes", "6")
    assert proc.returncode == 0 and "mean return" in proc.stdout, proc.stderr


@pytest.mark.parametrize("override, message", [
    ("algo.minibatch_size=64", "algo.minibatch_size: a recurrent policy's minibatches are whole env copies' rollouts; "
                               "expected a multiple of frames_per_batch / env.num_envs (24), got 64"),
    ("algo.shared_torso=true", "algo.shared_torso: a recurrent policy and critic have a recurrent layer each"),
])
def test_recurrent_refusals_are_one_line(tmp_path, override, message):
    proc = run_cli("deeprl.train", *tiny_with(override, base=["algo=recurrent_ppo", "env=memory",
                                                              "algo.frames_per_batch=768", "algo.minibatch_size=192"]),
                   f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode != 0 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    proc = run_cli("deeprl.train", "algo=recurrent_ppo", "env=gridworld", f"hydra.run.dir={tmp_path / 'g'}")
    assert proc.returncode != 0 and "env: a course MDP's policy is scored state by state" in proc.stderr
    # PPO itself, and its subclasses built on feed-forward parts, have no recurrent keys
    for algo in ("ppo", "rlhf"):
        proc = run_cli("deeprl.train", f"algo={algo}", "algo.recurrent=gru", f"hydra.run.dir={tmp_path / algo}")
        assert proc.returncode == 2 and proc.stderr.startswith("deeprl: error: algo.recurrent") and "Traceback" not in proc.stderr
        assert proc.stderr.count("\n") == 1, proc.stderr


@pytest.mark.slow
def test_a_recurrent_policy_solves_the_memory_task_and_a_feed_forward_one_does_not(tmp_path):
    """tuned/recurrent_ppo-memory.yaml (tuned/ppo-memory.yaml's settings with a GRU) solves it (seed 4: not one of
    the seeds its settings were chosen on); PPO with the same settings, without the GRU, stays near chance."""
    common = ["env=memory", "eval.video=false", "seed=4"]
    proc = run_cli("deeprl.train", "algo=recurrent_ppo", *common, f"hydra.run.dir={tmp_path / 'gru'}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(tmp_path / "gru")
    assert summary["solve_frames"] is not None and summary["eval_return_mean"] >= 0.9, summary
    proc = run_cli("deeprl.train", "algo=ppo", *common, "total_frames=20480", f"hydra.run.dir={tmp_path / 'mlp'}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(tmp_path / "mlp")["eval_return_mean"] < 0.5  # chance is 0: it cannot know the cue


@pytest.mark.slow
def test_recurrent_ppo_solves_cartpole_without_velocities_and_feed_forward_ppo_does_not(tmp_path):
    """The Done-when of recurrent policies: ``+pomdp=recurrent_ppo-cartpole`` (a GRU; chosen on seeds 0 and 10) reaches
    475, confirmed, on seed 1; PPO's tuned feed-forward config on the same observations does not in 100k frames."""
    proc = run_cli("deeprl.train", "algo=recurrent_ppo", "env=cartpole", "+pomdp=recurrent_ppo-cartpole", "seed=1",
                   "eval.video=false",
                   f"hydra.run.dir={tmp_path / 'gru'}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(tmp_path / "gru")
    assert summary["solve_frames"] is not None and summary["eval_return_mean"] >= 475, summary
    proc = run_cli("deeprl.train", "algo=ppo", "env=cartpole", "env.velocities=false", "total_frames=100000", "seed=1",
                   "eval.video=false", f"hydra.run.dir={tmp_path / 'mlp'}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(tmp_path / "mlp")
    assert summary["solve_frames"] is None and summary["eval_return_mean"] < 475, summary


def _rewrite_config(run, edit) -> None:
    import yaml

    config = yaml.safe_load((run / "config.yaml").read_text())
    edit(config["algo"])
    (run / "config.yaml").write_text(yaml.safe_dump(config))


def test_runs_from_before_recurrent_ppo_had_its_module_still_evaluate(tmp_path):
    """Then PPO's keys held ``recurrent: none|lstm|gru`` and its sizes, and recurrent PPO was ``algo=ppo``;
    before that, PPO had no recurrent keys at all."""
    import deeprl

    tiny = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=128", "algo.minibatch_size=64", "eval.episodes=2",
            "logger=none", "eval.video=false"]
    feed_forward = tmp_path / "ppo"
    deeprl.learn("ppo", "cartpole", run_dir=feed_forward, overrides=tiny)
    _rewrite_config(feed_forward, lambda algo: algo.update(recurrent="none", recurrent_size=64, recurrent_layers=1))
    assert deeprl.evaluate_run(feed_forward, episodes=2).shape == (2,)
    _rewrite_config(feed_forward, lambda algo: [algo.pop(key) for key in ("recurrent", "recurrent_size", "recurrent_layers")])
    assert deeprl.evaluate_run(feed_forward, episodes=2).shape == (2,)
    recurrent = tmp_path / "recurrent"
    deeprl.learn("recurrent_ppo", "memory", run_dir=recurrent, overrides=[*tiny[:2], "algo.frames_per_batch=72",
                                                                          "algo.minibatch_size=72", *tiny[4:]])
    _rewrite_config(recurrent, lambda algo: algo.update(name="ppo"))
    assert deeprl.evaluate_run(recurrent, episodes=2).shape == (2,)
