"""TorchRL's loss modules and value functions as the oracle of deeprl's own math.

Each algorithm writes its update in plain torch in its module; here TorchRL's maintained
implementation gets the same parameters and the same batch, and the losses and their gradients
must agree to 1e-5. Every batch holds terminated and truncated steps (a terminated step must not
bootstrap, a truncated one must), so that a slip in either side's handling of the two shows.
"""

import pytest
import torch
from tensordict import TensorDict
from torchrl.objectives import A2CLoss, ClipPPOLoss, DQNLoss, ReinforceLoss, SACLoss, TD3Loss
from torchrl.objectives.value.functional import generalized_advantage_estimate, td1_return_estimate, td_lambda_return_estimate

from deeprl.algos import algorithms
from deeprl.algos.policy_gradient import discounted_returns, generalized_advantages
from deeprl.train import resolve_config

TOL = dict(atol=1e-5, rtol=1e-5)


def _flags(shape, generator):
    """(terminated, truncated, done) with both kinds of ending, never on the same step."""
    terminated = torch.rand(shape, generator=generator) < 0.15
    truncated = (torch.rand(shape, generator=generator) < 0.15) & ~terminated
    terminated.view(-1)[0], truncated.view(-1)[1] = True, True  # at least one of each
    truncated.view(-1)[0], terminated.view(-1)[1] = False, False
    return terminated, truncated, terminated | truncated


def _with_endings(batch: TensorDict, seed: int = 0) -> TensorDict:
    """The batch with terminated and truncated steps planted in its ``next`` flags."""
    terminated, truncated, done = _flags(batch["next", "terminated"].shape, torch.Generator().manual_seed(seed))
    batch["next", "terminated"], batch["next", "truncated"], batch["next", "done"] = terminated, truncated, done
    return batch


def _agent(algo: str, env: str, *overrides: str):
    cfg = resolve_config([f"algo={algo}", f"env={env}", *overrides])
    cls = algorithms()[algo]
    torch.manual_seed(0)
    env = cls.make_train_env(cfg, num_envs=4, seed=0)
    return cls(cfg, env), env, cfg


def _grads(params) -> list[torch.Tensor]:
    return [torch.zeros_like(p) if p.grad is None else p.grad.clone() for p in params]


def _agree(ours: torch.Tensor, theirs: torch.Tensor, params) -> None:
    """The two losses are equal and so are their gradients with respect to ``params``."""
    params = list(params)
    torch.testing.assert_close(ours, theirs, **TOL)
    for p in params:
        p.grad = None
    ours.backward(retain_graph=True)
    mine = _grads(params)
    for p in params:
        p.grad = None
    theirs.backward(retain_graph=True)
    reference = _grads(params)
    assert any(g.abs().sum() > 0 for g in mine), "the loss moves no parameter"
    for a, b in zip(mine, reference):
        torch.testing.assert_close(a, b, **TOL)


# ---- the on-policy family's returns and advantages ----------------------------------------------


@pytest.mark.parametrize("gamma, lmbda", [(0.99, 0.95), (0.9, 1.0), (0.5, 0.0)])
def test_gae_is_torchrls(gamma, lmbda):
    g = torch.Generator().manual_seed(1)
    shape = (3, 17, 1)  # [envs, time, 1]
    reward, value, next_value = (torch.randn(shape, generator=g) for _ in range(3))
    terminated, _, done = _flags(shape, g)
    ours = generalized_advantages(reward, value, next_value, terminated, done, gamma, lmbda)
    theirs, target = generalized_advantage_estimate(gamma, lmbda, value, next_value, reward, done, terminated)
    torch.testing.assert_close(ours, theirs, **TOL)
    torch.testing.assert_close(ours + value, target, **TOL)


@pytest.mark.parametrize("gamma", [0.99, 0.5])
def test_discounted_returns_are_torchrls_td1(gamma):
    g = torch.Generator().manual_seed(2)
    shape = (3, 17, 1)
    reward, next_value = torch.randn(shape, generator=g), torch.randn(shape, generator=g)
    terminated, _, done = _flags(shape, g)
    ours = discounted_returns(reward, next_value, terminated, done, gamma)
    torch.testing.assert_close(ours, td1_return_estimate(gamma, next_value, reward, done, terminated), **TOL)


@pytest.mark.parametrize("gamma, lmbda", [(0.99, 0.65), (0.9, 1.0), (0.5, 0.0)])
def test_pqns_q_lambda_targets_are_torchrls_td_lambda_returns_of_the_greedy_value(gamma, lmbda):
    """With V(s') = max_a Q(s', a) as the next state's value, PQN's Q(lambda) targets are TD(lambda) returns."""
    from deeprl.algos.pqn import q_lambda_returns

    g = torch.Generator().manual_seed(3)
    shape = (3, 17, 1)
    reward, next_value = torch.randn(shape, generator=g), torch.randn(shape, generator=g)
    terminated, _, done = _flags(shape, g)
    ours = q_lambda_returns(reward, next_value, terminated, done, gamma, lmbda)
    theirs = td_lambda_return_estimate(gamma, lmbda, next_value, reward, done, terminated)
    torch.testing.assert_close(ours, theirs, **TOL)


def _rollout(agent, env, steps: int = 16) -> TensorDict:
    """A rollout of the agent's policy [envs, time] with endings planted, its advantages written,
    then the policy moved a little, so that the ratio pi / pi_old is not 1."""
    with torch.no_grad():
        data = env.rollout(steps, agent.actor, break_when_any_done=False)
    data = _with_endings(data)
    agent.advantages(data)
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return data.reshape(-1)


def _on_policy_params(agent):
    return [*agent.actor.parameters(), *agent.critic.parameters()]


def test_reinforce_is_torchrls_reinforce_loss():
    agent, env, cfg = _agent("reinforce", "cartpole", "algo.normalize_advantage=false")
    batch = _rollout(agent, env)
    ours = agent.losses(batch.clone())
    theirs = ReinforceLoss(agent.actor, agent.critic, loss_critic_type=cfg.algo.value_loss, functional=False)(batch.clone())
    _agree(ours.terms["policy"], theirs["loss_actor"], _on_policy_params(agent))
    _agree(ours.terms["value"], theirs["loss_value"], _on_policy_params(agent))


@pytest.mark.parametrize("env", ["cartpole", "pendulum"])
def test_a2c_is_torchrls_a2c_loss(env):
    agent, env_, cfg = _agent("a2c", env, "algo.normalize_advantage=false", "algo.entropy_coef=0.05")
    batch = _rollout(agent, env_)
    a = cfg.algo
    oracle = A2CLoss(agent.actor, agent.critic, entropy_coeff=a.entropy_coef, critic_coeff=a.value_coef,
                     loss_critic_type=a.value_loss, functional=False)
    torch.manual_seed(5)  # a tanh-Gaussian's entropy is one sample's -log pi: the same sample on both sides
    ours = agent.losses(batch.clone())
    torch.manual_seed(5)
    theirs = oracle(batch.clone())
    for mine, their in [("policy", "loss_objective"), ("value", "loss_critic"), ("entropy", "loss_entropy")]:
        _agree(ours.terms[mine], theirs[their], _on_policy_params(agent))


@pytest.mark.parametrize("env, extra", [("cartpole", []), ("cartpole", ["algo.clip_value=0.1", "algo.value_loss=smooth_l1"]),
                                        ("pendulum", []), ("cartpole", ["algo.normalize_advantage=false"])])
def test_ppo_is_torchrls_clip_ppo_loss(env, extra):
    agent, env_, cfg = _agent("ppo", env, "algo.entropy_coef=0.05", *extra)
    batch = _rollout(agent, env_)
    a = cfg.algo
    oracle = ClipPPOLoss(agent.actor, agent.critic, clip_epsilon=a.clip_epsilon, entropy_coeff=a.entropy_coef,
                         critic_coeff=a.value_coef, loss_critic_type=a.value_loss, normalize_advantage=a.normalize_advantage,
                         clip_value=a.clip_value, functional=False, log_explained_variance=False)
    torch.manual_seed(5)
    ours = agent.losses(batch.clone())
    torch.manual_seed(5)
    theirs = oracle(batch.clone())
    assert 0 < theirs["clip_fraction"] < 1  # the clip is exercised on some steps, not all
    for mine, their in [("policy", "loss_objective"), ("value", "loss_critic"), ("entropy", "loss_entropy")]:
        _agree(ours.terms[mine], theirs[their], _on_policy_params(agent))
    torch.testing.assert_close(ours.diagnostics["approx_kl"], theirs["kl_approx"], **TOL)
    torch.testing.assert_close(ours.diagnostics["clip_fraction"], theirs["clip_fraction"], **TOL)


# ---- the off-policy family --------------------------------------------------------------------


def _transitions(env, n: int = 64) -> TensorDict:
    """``n`` transitions of random actions, flat, with endings planted."""
    data = env.rollout(-(-n // env.batch_size[0]), break_when_any_done=False).reshape(-1)[:n]
    return _with_endings(data.exclude("episode_reward", ("next", "episode_reward")))


def _move_target(target: torch.nn.Module) -> None:
    """Move a target network away from its online network, as training does."""
    with torch.no_grad():
        for p in target.parameters():
            p.add_(0.1 * torch.randn_like(p))


@pytest.mark.parametrize("double_dqn", [False, True])
@pytest.mark.parametrize("loss", ["l2", "smooth_l1"])
def test_dqn_is_torchrls_dqn_loss(double_dqn, loss):
    agent, env, cfg = _agent("dqn", "cartpole", f"algo.double_dqn={str(double_dqn).lower()}", f"algo.loss={loss}",
                             "algo.gamma=0.9")
    batch = _transitions(env)
    _move_target(agent.target_network)
    oracle = DQNLoss(agent.actor, loss_function=loss, delay_value=True, double_dqn=double_dqn,
                     action_space=env.action_spec_unbatched)
    oracle.make_value_estimator(gamma=cfg.algo.gamma)
    _copy_target(oracle.target_value_network_params, agent.target_network)
    _agree(agent.losses(batch.clone()).total, oracle(batch.clone())["loss"], agent.q_network.parameters())


def _copy_target(target_params, target_network: torch.nn.Module) -> None:
    """TorchRL's target parameters (a copy of the Q-actor's, keyed as it) set to deeprl's target network's."""
    flat = target_params.flatten_keys(".")
    theirs = {name.split(".", 3)[-1]: name for name in flat.keys()}  # "module.0.module.<the network's own name>"
    for name, p in target_network.named_parameters():
        flat[theirs[name]].data.copy_(p)


def test_n_step_dqn_is_torchrls_dqn_loss():
    from torchrl.envs import MultiStepTransform

    agent, env, cfg = _agent("dqn", "cartpole", "algo.n_steps=3", "algo.gamma=0.9", "algo.double_dqn=true")
    n_step = MultiStepTransform(3, cfg.algo.gamma, done_key="done", done_keys=["done"])
    rollout = _with_endings(env.rollout(20, break_when_any_done=False).exclude("episode_reward", ("next", "episode_reward")))
    batch = n_step.inv(rollout).reshape(-1)
    assert "steps_to_next_obs" in batch.keys() and (batch["steps_to_next_obs"] < 3).any()  # windows cut short too
    _move_target(agent.target_network)
    oracle = DQNLoss(agent.actor, loss_function=cfg.algo.loss, delay_value=True, double_dqn=True,
                     action_space=env.action_spec_unbatched)
    oracle.make_value_estimator(gamma=cfg.algo.gamma)
    _copy_target(oracle.target_value_network_params, agent.target_network)
    _agree(agent.losses(batch.clone()).total, oracle(batch.clone())["loss"], agent.q_network.parameters())


def _stacked_critics(oracle_params, critics) -> None:
    """TorchRL's stacked [2, ...] critic parameters set to deeprl's two critics'."""
    flat = oracle_params.flatten_keys(".")
    for i, critic in enumerate(critics):
        for name, p in critic.named_parameters():
            flat[name].data[i].copy_(p)


def _critic_grads_agree(ours: torch.Tensor, theirs: torch.Tensor, critics, oracle_params) -> None:
    """The critics' loss and its gradients, deeprl's on its two critics, TorchRL's on its stack of them."""
    torch.testing.assert_close(ours, theirs, **TOL)
    ours.backward(retain_graph=True)
    theirs.backward(retain_graph=True)
    flat = oracle_params.flatten_keys(".")
    for i, critic in enumerate(critics):
        for name, p in critic.named_parameters():
            assert p.grad is not None and p.grad.abs().sum() > 0
            torch.testing.assert_close(p.grad, flat[name].grad[i], **TOL)


def _sac_oracle(agent, env, a) -> SACLoss:
    """TorchRL's SAC loss on the agent's actor and twin critics, with its keys' loss, temperature and discount."""
    oracle = SACLoss(agent.actor, list(agent.critics), num_qvalue_nets=2, loss_function=a.loss, alpha_init=a.alpha_init,
                     action_spec=env.action_spec_unbatched, delay_qvalue=True)
    oracle.make_value_estimator(gamma=a.gamma)
    return oracle


def test_sac_is_torchrls_sac_loss():
    agent, env, cfg = _agent("sac", "pendulum", "algo.alpha_init=0.3")
    batch = _transitions(env)
    for target in agent.target_critics:
        _move_target(target)
    a = cfg.algo
    oracle = _sac_oracle(agent, env, a)
    _stacked_critics(oracle.qvalue_network_params, agent.critics)
    _stacked_critics(oracle.target_qvalue_network_params, agent.target_critics)
    torch.manual_seed(7)  # the critics' target samples a' ~ pi(.|s') first, then the actor's loss a ~ pi(.|s)
    ours = agent.losses(batch.clone())
    torch.manual_seed(7)
    theirs = oracle(batch.clone())
    _critic_grads_agree(ours.terms["qvalue"], theirs["loss_qvalue"], agent.critics, oracle.qvalue_network_params)
    _agree(ours.terms["actor"], theirs["loss_actor"], agent.actor.parameters())
    torch.testing.assert_close(ours.terms["alpha"], theirs["loss_alpha"], **TOL)
    ours.terms["alpha"].backward(retain_graph=True)
    theirs["loss_alpha"].backward()
    torch.testing.assert_close(agent.log_alpha.grad, oracle.log_alpha.grad, **TOL)


def _td3_oracle(agent, env, a) -> TD3Loss:
    """TorchRL's TD3 loss on the agent's actor and critics, with its keys' noise, loss and discount."""
    oracle = TD3Loss(agent.actor, list(agent.critics), action_spec=env.action_spec_unbatched, policy_noise=agent.policy_noise,
                     noise_clip=agent.noise_clip, loss_function=a.loss, delay_actor=True, delay_qvalue=True)
    oracle.make_value_estimator(gamma=a.gamma)
    return oracle


def test_td3_is_torchrls_td3_loss():
    agent, env, cfg = _agent("td3", "pendulum")
    batch = _transitions(env)
    _move_target(agent.target_actor)
    for target in agent.target_critics:
        _move_target(target)
    a = cfg.algo
    oracle = _td3_oracle(agent, env, a)
    _stacked_critics(oracle.qvalue_network_params, agent.critics)
    _stacked_critics(oracle.target_qvalue_network_params, agent.target_critics)
    target_actor = oracle.target_actor_network_params.flatten_keys(".")
    for name, p in agent.target_actor.named_parameters():
        target_actor[name].data.copy_(p)
    torch.manual_seed(7)  # the target policy's smoothing noise
    ours = agent.critic_loss(batch.clone()).total
    torch.manual_seed(7)
    theirs, _ = oracle.value_loss(batch.clone())
    _critic_grads_agree(ours, theirs, agent.critics, oracle.qvalue_network_params)
    their_actor_loss, _ = oracle.actor_loss(batch.clone())
    _agree(agent.actor_loss(batch.clone()).total, their_actor_loss, agent.actor.parameters())


# ---- the whole update: the loss's shape, where each term's gradient goes, one update's weights ------

DEEP = [("dqn", "cartpole", []), ("rainbow", "cartpole", []), ("pqn", "cartpole", []),
        ("reinforce", "cartpole", []), ("a2c", "cartpole", ["algo.entropy_coef=0.05"]),
        ("ppo", "cartpole", ["algo.entropy_coef=0.05"]), ("ppo", "pendulum", ["algo.entropy_coef=0.05"]),
        ("sac", "pendulum", []), ("td3", "pendulum", [])]


def _batch(agent, env) -> TensorDict:
    if agent.family == "on_policy":
        return _rollout(agent, env)
    batch = _transitions(env)
    for name, module in _modules(agent).items():
        if name.startswith("target"):
            _move_target(module)
    return batch


def _loss_computations(agent) -> list[str]:
    """The methods an update computes its Loss with (TD3's actor's at its delayed update)."""
    return ["critic_loss", "actor_loss"] if agent.name == "td3" else ["losses"]


def _modules(agent) -> dict[str, torch.nn.Module]:
    """The agent's networks (and SAC's temperature) by their checkpoint names."""
    return {name: c for name, c in agent.checkpoint_components().items() if isinstance(c, torch.nn.Module)}


def test_every_deep_algorithm_declares_its_loss_terms_and_is_tested_here():
    deep = {name for name, cls in algorithms().items() if cls.family in ("on_policy", "off_policy")}
    for name in deep:
        assert algorithms()[name].terms, name
    # PPO's losses, whose terms are PPO's: recurrent PPO's on sequences (tests/test_recurrent.py), GAIL's and
    # RLHF's with their own networks beside (tests/test_gail.py, test_rlhf.py)
    inherited = {"recurrent_ppo", "gail", "rlhf"}
    assert deep == {algo for algo, _, _ in DEEP} | inherited


@pytest.mark.parametrize("algo, env, extra", DEEP, ids=[f"{a}-{e}" for a, e, _ in DEEP])
def test_a_loss_is_the_sum_of_its_declared_terms_and_a_misnamed_term_is_an_error(algo, env, extra, monkeypatch):
    from deeprl.algos.contract import Loss, LossTermError

    agent, env_, _ = _agent(algo, env, *extra)
    batch = _batch(agent, env_)
    for method in _loss_computations(agent):
        loss = getattr(agent, method)(batch.clone())
        assert isinstance(loss, Loss) and loss.terms and set(loss.terms) <= set(agent.terms), (method, loss.terms)
        torch.testing.assert_close(loss.total, sum(loss.terms.values()), **TOL)  # no term left out of the total
        assert all(not value.requires_grad for value in loss.diagnostics.values())
    method = _loss_computations(agent)[0]
    real = getattr(agent, method)

    def misnamed(batch):
        loss = real(batch)
        first, *rest = loss.terms
        return Loss(loss.total, {f"{first}s": loss.terms[first], **{name: loss.terms[name] for name in rest}})

    monkeypatch.setattr(agent, method, misnamed)
    with pytest.raises(LossTermError, match=f"loss term '{next(iter(real(batch.clone()).terms))}s' is not one of its terms"):
        agent.update(batch.clone())


# term -> the modules its gradient must reach; every other module of the agent must get none
REACH = {
    "dqn": {"td": {"q_network"}},
    "rainbow": {"td": {"q_network"}},
    "pqn": {"td": {"actor"}},  # its Q-network, epsilon-greedy, is the on-policy family's actor
    "reinforce": {"policy": {"actor"}, "value": {"critic"}},
    "a2c": {"policy": {"actor"}, "value": {"critic"}, "entropy": {"actor"}},
    "ppo": {"policy": {"actor"}, "value": {"critic"}, "entropy": {"actor"}},
    "sac": {"qvalue": {"critics"}, "actor": {"actor"}, "alpha": {"temperature"}},
    "td3": {"qvalue": {"critics"}, "actor": {"actor"}},
}


@pytest.mark.parametrize("algo, env, extra", DEEP, ids=[f"{a}-{e}" for a, e, _ in DEEP])
def test_each_loss_term_moves_only_the_parameters_it_is_for(algo, env, extra):
    """SAC's actor term reading the critics without detaching them would put its gradient into the
    critics; the targets get none from any term."""
    agent, env_, _ = _agent(algo, env, *extra)
    batch = _batch(agent, env_)
    modules = _modules(agent)
    seen = set()
    for method in _loss_computations(agent):
        loss = getattr(agent, method)(batch.clone())
        for term, value in loss.terms.items():
            for module in modules.values():
                module.zero_grad(set_to_none=True)
            value.backward(retain_graph=True)
            reached = {name for name, module in modules.items()
                       if any(p.grad is not None and p.grad.abs().sum() > 0 for p in module.parameters())}
            assert reached == REACH[algo][term], (term, reached)
            seen.add(term)
    assert seen == set(REACH[algo])



def _reached(modules: dict[str, torch.nn.Module]) -> set[str]:
    """The modules that hold a nonzero gradient."""
    return {name for name, module in modules.items()
            if any(p.grad is not None and p.grad.abs().sum() > 0 for p in module.parameters())}


LEARNT_REWARD = [("gail", "discriminator"), ("rlhf", "reward_model")]


@pytest.mark.parametrize("algo, reward_net", LEARNT_REWARD, ids=[a for a, _ in LEARNT_REWARD])
def test_a_learnt_reward_is_fitted_apart_and_ppo_on_it_moves_only_the_policy_and_the_critic(algo, reward_net):
    """GAIL's discriminator steps and RLHF's reward model's fit reach their own network only; PPO's
    terms on the reward they give reach the actor and the critic, never the reward's network (a
    training reward left undetached would carry the policy's gradient into it) nor pi_sft."""
    from deeprl.algos.rlhf import fit_reward_model

    agent, env, _ = _agent(algo, "cartpole", "algo.entropy_coef=0.05",
                           "algo.demonstrations=unread" if algo == "gail" else "algo.sft=unread")
    modules = _modules(agent)
    for module in modules.values():
        module.zero_grad(set_to_none=True)
    with torch.no_grad():
        data = env.rollout(16, agent.actor, break_when_any_done=False)
    if algo == "gail":
        agent.expert = TensorDict({"observation": torch.randn(64, 4),
                                   "action": torch.nn.functional.one_hot(torch.randint(2, (64,)), 2)}, batch_size=[64])
        agent.update_discriminator(data)  # its own Adam steps
    else:
        steps = {"observation": data["observation"], "action": data["action"].argmax(-1), "valid": torch.ones(4, 16)}
        a, b = ({k: v[half] for k, v in steps.items()} for half in (slice(0, 2), slice(2, 4)))
        optimizer = torch.optim.Adam(agent.reward_net.parameters(), lr=1e-3)
        fit_reward_model(agent.reward_model, optimizer, (a, b, torch.tensor([1.0, 0.0])), 1, torch.Generator().manual_seed(0))
    assert _reached(modules) == {reward_net}
    batch = _rollout(agent, env)  # the advantages from the learnt reward (GAIL's discriminator steps first)
    for term, value in agent.losses(batch.clone()).terms.items():
        for module in modules.values():
            module.zero_grad(set_to_none=True)
        value.backward(retain_graph=True)
        assert _reached(modules) == REACH["ppo"][term], (term, _reached(modules))

def _detached_copy(oracle):
    """A TorchRL loss module with weights of its own: built on deeprl's modules, it would share their
    parameters, and deeprl's update would move the oracle's starting point."""
    import copy

    return copy.deepcopy(oracle)


def _oracle_step(optimizer: torch.optim.Optimizer, loss: torch.Tensor, max_grad_norm: float | None) -> None:
    """The step an update makes, as torch writes it: backward, the gradients' norm clipped, Adam's step."""
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if max_grad_norm is not None:
        torch.nn.utils.clip_grad_norm_([p for group in optimizer.param_groups for p in group["params"]], max_grad_norm)
    optimizer.step()


def _leaves(params) -> list[torch.Tensor]:
    return list(params.values(include_nested=True, leaves_only=True))


def _same_weights(module: torch.nn.Module, params, index: int | None = None) -> None:
    """``module``'s weights equal TorchRL's (a loss module's parameters, one slice of a stack)."""
    flat = params.flatten_keys(".")
    for name, p in module.named_parameters():
        theirs = flat[name] if index is None else flat[name][index]
        torch.testing.assert_close(p.detach(), theirs.detach(), **TOL)


def _snapshot(*modules) -> list[torch.Tensor]:
    return [p.detach().clone() for m in modules for p in m.parameters()]


def _moved(before: list[torch.Tensor], *modules) -> bool:
    return any(not torch.equal(a, p) for a, p in zip(before, (p for m in modules for p in m.parameters())))


def _adam_like(ours: torch.optim.Optimizer, groups: list[list[torch.Tensor]]) -> torch.optim.Adam:
    """Adam over ``groups`` with the learning rates and eps of ``ours``' param groups, in order."""
    return torch.optim.Adam([{"params": params, "lr": group["lr"], "eps": group["eps"]}
                             for params, group in zip(groups, ours.param_groups)])


def test_one_dqn_update_is_torchrls_dqn_loss_adams_step_and_soft_update():
    from torchrl.objectives import SoftUpdate

    overrides = ("algo.target_update=soft", "algo.tau=0.05", "algo.max_grad_norm=0.5", "algo.double_dqn=true")
    ours, env, cfg = _agent("dqn", "cartpole", *overrides)
    twin, _, _ = _agent("dqn", "cartpole", *overrides)
    batch = _transitions(env)
    torch.manual_seed(3)
    _move_target(ours.target_network)
    twin.target_network.load_state_dict(ours.target_network.state_dict())
    oracle = DQNLoss(twin.actor, loss_function=cfg.algo.loss, delay_value=True, double_dqn=True,
                     action_space=env.action_spec_unbatched)
    oracle.make_value_estimator(gamma=cfg.algo.gamma)
    updater = SoftUpdate(oracle, tau=cfg.algo.tau)  # it copies the online weights into the targets: set them after
    _copy_target(oracle.target_value_network_params, twin.target_network)
    before = _snapshot(ours.q_network, ours.target_network)

    ours.update(batch.clone())
    _oracle_step(_adam_like(ours.optimizer, [_leaves(oracle.value_network_params)]), oracle(batch.clone())["loss"],
                 cfg.algo.max_grad_norm)
    updater.step()

    assert _moved(before, ours.q_network, ours.target_network)
    _same_weights(ours.actor, oracle.value_network_params)
    target = oracle.target_value_network_params.flatten_keys(".")
    theirs = {name.split(".", 3)[-1]: name for name in target.keys()}  # keyed as the Q-actor: "module.0.module.<name>"
    for name, p in ours.target_network.named_parameters():
        torch.testing.assert_close(p.detach(), target[theirs[name]].detach(), **TOL)


@pytest.mark.parametrize("extra", [[], ["algo.clip_value=0.1"]])
def test_one_ppo_update_is_torchrls_clip_ppo_loss_and_adams_step(extra):
    ours, env, cfg = _agent("ppo", "cartpole", "algo.entropy_coef=0.05", *extra)
    batch = _rollout(ours, env)
    twin, _, _ = _agent("ppo", "cartpole", "algo.entropy_coef=0.05", *extra)
    twin.actor.load_state_dict(ours.actor.state_dict())  # the rollout moved ours' policy
    a = cfg.algo
    oracle = ClipPPOLoss(twin.actor, twin.critic, clip_epsilon=a.clip_epsilon, entropy_coeff=a.entropy_coef,
                         critic_coeff=a.value_coef, loss_critic_type=a.value_loss, normalize_advantage=a.normalize_advantage,
                         clip_value=a.clip_value, functional=False, log_explained_variance=False)
    before = _snapshot(ours.actor, ours.critic)

    ours.update(batch.clone())
    theirs = oracle(batch.clone())
    params = list(dict.fromkeys([*twin.actor.parameters(), *twin.critic.parameters()]))
    _oracle_step(_adam_like(ours.optimizer, [params]), theirs["loss_objective"] + theirs["loss_critic"] + theirs["loss_entropy"],
                 a.max_grad_norm)

    assert _moved(before, ours.actor, ours.critic)
    for mine, reference in ((ours.actor, twin.actor), (ours.critic, twin.critic)):
        for p, q in zip(mine.parameters(), reference.parameters()):
            torch.testing.assert_close(p, q, **TOL)


def test_one_sac_update_is_torchrls_sac_loss_adams_step_and_soft_update():
    from torchrl.objectives import SoftUpdate

    ours, env, cfg = _agent("sac", "pendulum", "algo.alpha_init=0.3", "algo.max_grad_norm=1.0")
    batch = _transitions(env)
    torch.manual_seed(3)
    for target in ours.target_critics:
        _move_target(target)
    a = cfg.algo
    oracle = _sac_oracle(ours, env, a)
    oracle = _detached_copy(oracle)  # its own actor's weights, so that ours' step does not move it
    updater = SoftUpdate(oracle, tau=a.tau)
    _stacked_critics(oracle.qvalue_network_params, ours.critics)
    _stacked_critics(oracle.target_qvalue_network_params, ours.target_critics)
    before = _snapshot(ours.actor, ours.critics, ours.target_critics)

    torch.manual_seed(7)
    ours.update(batch.clone())
    torch.manual_seed(7)
    theirs = oracle(batch.clone())
    networks = [*_leaves(oracle.actor_network_params), *_leaves(oracle.qvalue_network_params)]
    _oracle_step(_adam_like(ours.optimizer, [networks, [oracle.log_alpha]]),
                 theirs["loss_actor"] + theirs["loss_qvalue"] + theirs["loss_alpha"], a.max_grad_norm)
    updater.step()

    assert _moved(before, ours.actor, ours.critics, ours.target_critics)
    _same_weights(ours.actor, oracle.actor_network_params)
    for i in range(2):
        _same_weights(ours.critics[i], oracle.qvalue_network_params, i)
        _same_weights(ours.target_critics[i], oracle.target_qvalue_network_params, i)
    torch.testing.assert_close(ours.log_alpha.detach(), oracle.log_alpha.detach(), **TOL)


def test_one_td3_update_and_its_delayed_actor_step_are_torchrls_td3_loss_adams_steps_and_soft_update():
    from torchrl.objectives import SoftUpdate

    # Adam's first step barely depends on the gradient's scale (m / sqrt(v)): a clipping that is skipped shows only
    # where the clipped gradients come near Adam's eps, hence a norm this small
    ours, env, cfg = _agent("td3", "pendulum", "algo.max_grad_norm=1e-5")
    batch = _transitions(env)
    torch.manual_seed(3)
    _move_target(ours.target_actor)
    for target in ours.target_critics:
        _move_target(target)
    a = cfg.algo
    oracle = _td3_oracle(ours, env, a)
    oracle = _detached_copy(oracle)
    updater = SoftUpdate(oracle, tau=a.tau)
    _stacked_critics(oracle.qvalue_network_params, ours.critics)
    _stacked_critics(oracle.target_qvalue_network_params, ours.target_critics)
    target_actor = oracle.target_actor_network_params.flatten_keys(".")
    for name, p in ours.target_actor.named_parameters():
        target_actor[name].data.copy_(p)
    before = _snapshot(ours.actor, ours.critics, ours.target_actor, ours.target_critics)

    torch.manual_seed(7)  # the target policy's smoothing noise
    assert ours.update(batch.clone())["train/grad_norm"] > a.max_grad_norm
    assert ours.delayed_update(batch.clone())["train/actor_grad_norm"] > a.max_grad_norm  # both steps clipped
    torch.manual_seed(7)
    critic_loss, _ = oracle.value_loss(batch.clone())
    _oracle_step(_adam_like(ours.optimizer, [_leaves(oracle.qvalue_network_params)]), critic_loss, a.max_grad_norm)
    actor_loss, _ = oracle.actor_loss(batch.clone())
    _oracle_step(_adam_like(ours.actor_optimizer, [_leaves(oracle.actor_network_params)]), actor_loss, a.max_grad_norm)
    updater.step()

    assert _moved(before, ours.actor, ours.critics, ours.target_actor, ours.target_critics)
    _same_weights(ours.actor, oracle.actor_network_params)
    _same_weights(ours.target_actor, oracle.target_actor_network_params)
    for i in range(2):
        _same_weights(ours.critics[i], oracle.qvalue_network_params, i)
        _same_weights(ours.target_critics[i], oracle.target_qvalue_network_params, i)
