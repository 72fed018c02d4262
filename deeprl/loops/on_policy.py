"""The on-policy loop: collect ``algo.frames_per_batch`` frames from all env copies -> advantages
and value targets (the algorithm's ``advantages``) -> ``epochs`` passes of ``minibatches``
updates -> log, evaluate, checkpoint. REINFORCE, A2C and PPO differ in what they build
(``deeprl/algos/``), not in how this loop runs."""

from __future__ import annotations

import torch

from deeprl.config import resolve_device
from deeprl.envs import env_checkpoint_components
from deeprl.loops import collected_batches, compiled_update, make_collector, mean_scalars, new_state, push_weights
from deeprl.run.directory import Run, WorkerDied
from deeprl.run.evaluator import Evaluator
from deeprl.run.session import Session


def train(agent, run: Run, env, eval_env, scorer=None) -> dict:
    cfg = agent.cfg
    device = resolve_device(cfg.device)
    state = run.register_and_restore(new_state(), **agent.checkpoint_components(), **env_checkpoint_components(env))
    evaluator = Evaluator(cfg, run, eval_env, agent.eval_policy(), state, device, scorer=scorer)
    session = Session.open(cfg, run, env, state, evaluator)
    agent.prepare(run, env, state)
    collector = make_collector(cfg, env, agent.collection_policy(), session.remaining, type(agent).make_train_env, session.env_seed)
    update = compiled_update(agent, cfg)

    stopped_on_solve = False
    batches = collected_batches(collector, state)
    while True:
        try:
            data = next(batches)
        except StopIteration:
            break
        except WorkerDied:
            raise
        except (ValueError, RuntimeError):  # a distribution refusing NaN logits, say
            stop_if_actor_not_finite(session, agent.actor, env.reset(), "while collecting")
            raise
        session.collected(data)
        agent.set_progress(min(1.0, state["frames"] / cfg.total_frames))
        scalars, steps = epochs_of_updates(agent, update, data, session, device)
        state["updates"] += steps
        push_weights(collector, state["frames"])
        session.log_batch({
            **scalars,
            **session.count_batch_episodes(data, updated=bool(scalars)),
            **agent.batch_scalars(data),
            "train/explained_variance": explained_variance(data) if agent.critic is not None else None,
        })
        stopped_on_solve = session.end_batch()
        if stopped_on_solve:
            break
    session.close(collector)

    course = scorer.policy_view(run, agent.actor, state["frames"], device) if scorer is not None else {}
    return evaluator.finish(state["frames"], stopped_on_solve, **course, **agent.run_summary())


def epochs_of_updates(agent, update, data, session: Session, device) -> tuple[dict[str, torch.Tensor], int]:
    """Advantages for the whole batch ``[envs, time]`` before any update, then ``agent.epochs``
    passes over the kept steps in ``agent.minibatches`` random minibatches (with ``agent.sequences``,
    of whole env copies, each its rollout ``[time]`` in order); (the updates' mean scalars, the number
    of updates)."""
    agent.advantages(data)
    flat = data if agent.sequences else data.reshape(-1)
    keep = agent.keep(data)
    if keep is not None:
        flat = flat[keep.reshape(-1)]
    updates = []
    for _ in range(agent.epochs if flat.shape[0] else 0):  # REINFORCE: no complete episode yet
        order = torch.randperm(flat.shape[0], device=device)
        for chunk in order.chunk(agent.minibatches):
            try:
                updates.append(update(flat[chunk]))
            except (ValueError, RuntimeError):
                stop_if_actor_not_finite(session, agent.actor, flat[chunk], "in the loss")
                raise
    scalars = mean_scalars(updates)
    # A loss that is not finite because the policy's own outputs are not is named for them (a
    # categorical over NaN logits gives NaN losses, not an error): one check per batch, not per update.
    if not all(bool(torch.isfinite(value).all()) for tag, value in scalars.items() if tag.startswith("loss/")):
        stop_if_actor_not_finite(session, agent.actor, flat, "in the loss")
    return scalars, len(updates)


@torch.no_grad()
def stop_if_actor_not_finite(session: Session, actor, batch, where: str) -> None:
    """After an error or a non-finite loss in ``where``: if the actor's distribution parameters
    (logits, or loc and scale) on ``batch`` are not finite, the run has diverged (torch's
    distributions refuse some NaN parameters with an error of their own); stop it so."""
    params = actor[0](batch.select(*actor[0].in_keys, strict=False).clone())  # a recurrent one's hidden state too
    if not all(torch.isfinite(params[key]).all() for key in actor[0].out_keys):
        session.stop_diverged(f"actor {', '.join(actor[0].out_keys)} ({where})", float("nan"))


def explained_variance(data) -> torch.Tensor | None:
    """1 - Var(target - V) / Var(target) over the batch: how much of the returns the critic explains."""
    target, value = data.get("value_target", None), data.get("state_value", None)
    if target is None or value is None:
        return None
    var = target.var()
    return 1 - (target - value).var() / var if var > 0 else None
