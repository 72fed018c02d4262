"""The off-policy loop: a TorchRL collector over a batch of env copies -> a replay buffer ->
``updates_per_batch`` updates on sampled minibatches -> log, evaluate, checkpoint. DQN today;
any :class:`~deeprl.algos.contract.OffPolicyAlgorithm` (SAC, TD3) runs on it unchanged."""

from __future__ import annotations

from torchrl.data import LazyTensorStorage, ReplayBuffer, TensorDictReplayBuffer

from deeprl.config import resolve_device
from deeprl.envs import env_checkpoint_components
from deeprl.loops import collected_batches, compiled_update, make_collector, mean_scalars, new_state, push_weights
from deeprl.run.directory import Run
from deeprl.run.evaluator import Evaluator
from deeprl.run.replay_priorities import PRIORITY
from deeprl.run.replay_storage import save_filled_part_only
from deeprl.run.session import Session, whole_batches


def train(agent, run: Run, env, eval_env, scorer=None) -> dict:
    cfg, algo = agent.cfg, agent.cfg.algo
    device = resolve_device(cfg.device)

    # ---- experience replay ------------------------------------------------------------------
    storage, sampler = LazyTensorStorage(algo.buffer_size, device=device), agent.replay_sampler()
    if sampler is None:
        replay_buffer = ReplayBuffer(storage=storage, batch_size=algo.batch_size)
    else:  # each sample carries its storage "index" and "priority_weight"; update sets its PRIORITY
        replay_buffer = TensorDictReplayBuffer(storage=storage, sampler=sampler, batch_size=algo.batch_size,
                                               priority_key=PRIORITY)
    save_filled_part_only(replay_buffer.storage)  # checkpoints hold the transitions, not the capacity

    # ---- checkpoints (restored when resuming), evaluation, bookkeeping -------------------
    state = run.register_and_restore(new_state(), **agent.checkpoint_components(), **env_checkpoint_components(env),
                              replay_buffer=replay_buffer)
    evaluator = Evaluator(cfg, run, eval_env, agent.eval_policy(), state, device, scorer=scorer)
    session = Session.open(cfg, run, env, state, evaluator)
    collector = make_collector(  # whole batches: Session rounds the budget up, and the warm-up here
        cfg, env, agent.behaviour_policy(), session.remaining, type(agent).make_train_env, session.env_seed,
        init_random_frames=whole_batches(algo.warmup_frames - state["frames"], algo.frames_per_batch),
    )
    update = compiled_update(agent, cfg)

    # ---- training loop ----------------------------------------------------------------------
    stopped_on_solve = False
    for data in collected_batches(collector, state):
        agent.collected(session.collected(data))
        ready = agent.replayable(data)
        if ready is not None:
            replay_buffer.extend(ready)
        agent.set_progress(min(1.0, state["frames"] / cfg.total_frames))
        scalars = {}
        if state["frames"] >= algo.warmup_frames and len(replay_buffer) >= algo.batch_size:
            scalars = mean_scalars(updates(agent, update, replay_buffer, state["updates"], algo.updates_per_batch))
            state["updates"] += algo.updates_per_batch
        push_weights(collector, state["frames"])
        session.log_batch({**session.count_batch_episodes(data, updated=bool(scalars)), **agent.batch_scalars(data), **scalars})
        stopped_on_solve = session.end_batch()
        if stopped_on_solve:
            break
    session.close(collector)

    # ---- final greedy evaluation on fresh episodes, summary.json --------------------------
    return evaluator.finish(state["frames"], stopped_on_solve)


def updates(agent, update, replay_buffer, done: int, n: int):
    """``n`` updates on fresh samples, ``done`` updates made before; after every
    ``agent.update_delay``-th update (counted over the run), the delayed one on the same sample."""
    for i in range(done, done + n):
        sample = replay_buffer.sample()
        scalars = dict(update(sample))
        if PRIORITY in sample.keys():  # a prioritized buffer: the update's losses are the new priorities
            replay_buffer.update_priority(sample["index"], sample[PRIORITY])
        if agent.update_delay is not None and (i + 1) % agent.update_delay == 0:
            scalars.update(agent.delayed_update(sample))
        yield scalars
