"""Deep Q-Network (Mnih et al., 2015) from TorchRL parts.

Q-learning with a neural network: the TD target  r + gamma * max_a' Q_target(s', a')  is
regressed by Q(s, a). Two ideas make it stable: experience replay (learn from random
minibatches of past transitions, not the correlated latest ones) and a target network (a
slowly moving copy of Q that holds the target still). Double DQN picks a' with the online
network and values it with the target one, removing the max operator's upward bias.

Termination vs truncation: the TD target bootstraps through truncation (time limit, the
state still has a future) and not through termination (the episode really ended); DQNLoss's
TD(0) estimator reads ("next", "terminated") for that, and the env keeps the two apart.

n-step returns (``algo.n_steps`` > 1, as in Rainbow): the target becomes
r_t + gamma r_t+1 + ... + gamma^(k-1) r_t+k-1 + gamma^k max_a' Q_target(s_t+k, a'), k = n, or
fewer where the episode ends inside the window; the "next" entries (observation, terminated,
truncated) then come from the window's last step and DQNLoss discounts by gamma^k.

Reads top to bottom: env setup, Q-network and policy, loss and target network, replay
buffer, checkpointing, training loop, final evaluation.
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictSequential
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.envs import MultiStepTransform
from torchrl.modules import EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss, HardUpdate, SoftUpdate

from deeprl.config import policy_acceleration, resolve_device
from deeprl.nets import build_network
from deeprl.run import Evaluator, Run, Session, make_adam, save_filled_part_only, seeded_envs, whole_batches

# Entries of a collected batch that DQNLoss never reads (the actor's outputs, the episode bookkeeping,
# the collector's trajectory ids): kept out of the replay buffer's memory and checkpoints.
NOT_REPLAYED = ("action_value", "chosen_action_value", "episode_reward", "step_count", "collector",
                ("next", "episode_reward"), ("next", "step_count"), ("next", "original_reward"))


def make_q_actor(cfg: DictConfig, env, network=None) -> QValueActor:
    """Q-network wrapped as a greedy actor: observation -> action_value -> argmax action."""
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims :]
    action_spec = env.action_spec_unbatched
    q_net = build_network(
        cfg.network if network is None else network, obs_shape, action_spec.space.n, "Q-network"
    )
    return QValueActor(q_net, in_keys=["observation"], spec=action_spec).to(resolve_device(cfg.device))


def make_loss(algo: DictConfig, actor: QValueActor, action_spec) -> tuple[DQNLoss, SoftUpdate | HardUpdate]:
    """DQNLoss with a target copy of the Q-network, and the rule that moves that copy."""
    loss_module = DQNLoss(
        actor,
        loss_function=algo.loss,  # smooth_l1 (Huber) or l2
        delay_value=True,  # keep a target copy of the Q-network
        double_dqn=algo.double_dqn,
        action_space=action_spec,
    )
    # TD(0) target r + gamma * (1 - terminated) * Q_target(s', a'): truncation still bootstraps.
    loss_module.make_value_estimator(gamma=algo.gamma)
    if algo.target_update == "soft":
        target_updater = SoftUpdate(loss_module, tau=algo.tau)
    else:
        target_updater = HardUpdate(loss_module, value_network_update_interval=algo.target_update_interval)
    return loss_module, target_updater


def make_n_step(algo: DictConfig) -> MultiStepTransform | None:
    """The replay buffer's n-step windows (``algo.n_steps`` > 1), stitched across batches per env
    copy: ``.inv(batch)`` returns the batch's steps n behind, their "next" entries from the
    window's last step. Only "done" cuts the windows; "terminated"/"truncated" are gathered with
    the observation, so a window that ends in a termination does not bootstrap (with TorchRL's
    default done_keys they would keep step t's flags and bootstrap from the terminal state)."""
    if algo.n_steps == 1:
        return None
    return MultiStepTransform(algo.n_steps, algo.gamma, done_key="done", done_keys=["done"])


def train(cfg: DictConfig, run: Run, network=None) -> dict:
    algo = cfg.algo
    device = resolve_device(cfg.device)

    # ---- env setup: training copies and a separate evaluation instance ---------------------
    env, eval_env = seeded_envs(cfg)

    # ---- Q-network and epsilon-greedy behaviour policy -------------------------------------
    actor = make_q_actor(cfg, env, network)
    exploration = EGreedyModule(
        env.action_spec_unbatched,
        eps_init=algo.eps_start,
        eps_end=algo.eps_end,
        annealing_num_steps=algo.eps_anneal_frames,
    ).to(device)
    policy = TensorDictSequential(actor, exploration)

    # ---- loss (TD error) and target network ------------------------------------------------
    loss_module, target_updater = make_loss(algo, actor, env.action_spec_unbatched)
    optimizer = make_adam(loss_module.parameters(), lr=algo.lr)
    # Optional linear decay of the step size to lr_end over the budget: late, small steps keep a
    # solved policy from being unlearned when the buffer fills with only successful episodes.
    lr_end = algo.lr if algo.lr_end is None else algo.lr_end

    # ---- experience replay ------------------------------------------------------------------
    replay_buffer = ReplayBuffer(
        storage=LazyTensorStorage(algo.buffer_size, device=device),
        batch_size=algo.batch_size,
    )
    save_filled_part_only(replay_buffer.storage)  # checkpoints hold the transitions, not the capacity

    n_step = make_n_step(algo)  # None for 1-step targets

    # ---- checkpointing (restores everything when resuming) ---------------------------------
    state = run.checkpointing(
        {"frames": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0},
        q_network=actor,
        loss=loss_module,  # holds the target network's parameters
        target_updater=target_updater,
        optimizer=optimizer,
        exploration=exploration,  # epsilon
        replay_buffer=replay_buffer,
    )
    # ---- training loop ----------------------------------------------------------------------
    # Periodic greedy evaluation; on a course MDP (one-hot observations) the greedy policy is
    # also scored against value iteration's (optimal-action fraction, return gap).
    evaluator = Evaluator(cfg, run, eval_env, actor, state, device)
    session = Session(cfg, run, env, state, evaluator)
    stopped_on_solve = False
    collector = None
    if session.remaining > 0:  # whole batches: Session rounds the budget up, and the warm-up here
        collector = Collector(
            env,
            policy,
            frames_per_batch=algo.frames_per_batch,
            total_frames=session.remaining,
            init_random_frames=whole_batches(algo.warmup_frames - state["frames"], algo.frames_per_batch),
            device=device,
            storing_device=device,
            auto_register_policy_transforms=False,  # the Q-actor needs no extra env transforms
            **policy_acceleration(cfg),
        )
    params = list(loss_module.parameters())
    for data in collector or ():
        exploration.step(session.collected(data))
        ready = data if n_step is None else n_step.inv(data)  # n-step: the batch's steps n behind
        if ready is not None:  # None until the first n steps of each copy are in
            replay_buffer.extend(ready.reshape(-1).exclude(*NOT_REPLAYED))

        # Gradient steps on random minibatches, once past the warm-up.
        td_loss = grad_norm = None
        progress_fraction = min(1.0, state["frames"] / cfg.total_frames)
        for group in optimizer.param_groups:
            group["lr"] = algo.lr + (lr_end - algo.lr) * progress_fraction
        if state["frames"] >= algo.warmup_frames and len(replay_buffer) >= algo.batch_size:
            td_loss = torch.zeros((), device=device)
            for _ in range(algo.updates_per_batch):
                sample = replay_buffer.sample()
                loss = loss_module(sample)["loss"]
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                if algo.max_grad_norm is not None:
                    grad_norm = torch.nn.utils.clip_grad_norm_(params, algo.max_grad_norm)
                optimizer.step()
                target_updater.step()
                td_loss += loss.detach()
            td_loss /= algo.updates_per_batch
            state["updates"] += algo.updates_per_batch
        collector.update_policy_weights_()

        # Logging: one sync per batch, not per step.
        q_values = data.get("chosen_action_value", None)  # absent during random warm-up
        session.log_batch(
            {
                **session.episode_scalars(data, updated=td_loss is not None),
                "train/epsilon": exploration.eps,
                "train/q_mean": q_values.mean() if q_values is not None else None,
                "loss/td": td_loss,
                "train/lr": optimizer.param_groups[0]["lr"],
                "train/grad_norm": grad_norm,
            },
        )

        stopped_on_solve = session.end_batch()
        if stopped_on_solve:
            break
    session.close(collector)

    # ---- final greedy evaluation on fresh episodes, summary.json --------------------------
    return evaluator.finish(state["frames"], stopped_on_solve)


def make_eval_policy(cfg: DictConfig, env, network=None):
    """The greedy policy for ``deeprl.evaluate`` and the checkpoint component that holds it."""
    actor = make_q_actor(cfg, env, network)
    return actor, {"q_network": actor}
