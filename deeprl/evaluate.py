"""``python -m deeprl.evaluate <run dir> [--episodes N] [--seed S] [--record]``: replay a run's latest
checkpoint greedily and print the mean return; ``--record`` also writes the episodes as demonstrations."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from deeprl.config import ConfigError, apply_threads, resolve_device
from deeprl.config.arguments import OneLineParser, add_run_directory_flags, integer
from deeprl.config.files import run_config

if TYPE_CHECKING:
    import torch


def run_on_its_env(run_dir, episodes, network, seed, trust_run_code, load_unverified):
    """``(config, env of `episodes` copies, greedy policy)`` of a finished run, seeded."""
    import torch

    from deeprl.algos import catalogue
    from deeprl.algos.experts import run_policy
    from deeprl.config.validation import algorithm, check_env_registered
    from deeprl.envs import freeze_observation_statistics, make_env
    from deeprl.envs.from_config import evaluation_env_kwargs
    from deeprl.seeding import seed_everything

    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes: expected an integer >= 1, got {episodes!r}")
    cfg = run_config(run_dir, network, trust_run_code)  # checked before its env is built
    known = catalogue()  # installed packages' algorithms load here, and the envs they register with them
    check_env_registered(cfg.env.name)  # an env the training program registered, and this process has not
    seed = cfg.seed + cfg.eval.seed_offset if seed is None else seed
    apply_threads(cfg.get("threads", "auto"))  # runs from before the threads key have none
    seed_everything(seed)
    device = resolve_device(cfg.device if cfg.device != "cuda" or torch.cuda.is_available() else "cpu")
    env = make_env(cfg.env.name, episodes, device, seed=seed, **evaluation_env_kwargs(cfg.env))
    for transform in algorithm(cfg.algo.name, known).load().policy_env_transforms(cfg):  # a recurrent policy's
        env.append_transform(transform)
    policy, _ = run_policy(run_dir, env, network, trust_run_code=trust_run_code, load_unverified=load_unverified)
    freeze_observation_statistics(env)
    return cfg, env, policy


def evaluate_run(run_dir: str | Path, episodes: int = 20, network=None, seed: int | None = None, *,
                 trust_run_code: bool = False, load_unverified: bool = False) -> torch.Tensor:
    """Greedy returns of ``episodes`` episodes of the latest checkpoint in ``run_dir`` (ε-greedy where the
    run's ``eval.epsilon`` is above 0, as its own evaluations were).

    ``network`` is needed only for runs trained with a Python-API network (as given to ``learn``).
    A run directory may come from anyone: its config runs only the networks deeprl ships unless
    ``trust_run_code``, and a checkpoint without file digests loads only with ``load_unverified``.
    """
    # torch and torchrl in the functions called, not at the top: --help and a bad argument answer without them
    from deeprl.run.evaluator import evaluate_policy, evaluation_policy

    cfg, env, policy = run_on_its_env(run_dir, episodes, network, seed, trust_run_code, load_unverified)
    acting = evaluation_policy(policy, env, cfg.eval.get("epsilon", 0.0))  # as the run's evaluations acted
    return evaluate_policy(env, acting, int(cfg.env.get("max_episode_steps", 10_000)))


def record_run(run_dir: str | Path, episodes: int = 20, network=None, seed: int | None = None, *,
               trust_run_code: bool = False, load_unverified: bool = False) -> tuple[torch.Tensor, Path]:
    """Record ``episodes`` greedy episodes of the run as demonstrations in ``run_dir/demonstrations``
    (their format: :mod:`deeprl.algos.experts`); returns their returns and the directory."""
    from deeprl.algos.experts import DEMONSTRATIONS, record, save_demonstrations

    cfg, env, policy = run_on_its_env(run_dir, episodes, network, seed, trust_run_code, load_unverified)
    demonstrations = record(env, policy, int(cfg.env.get("max_episode_steps", 10_000)))
    returns = demonstrations["next", "reward"].reshape(-1).double().new_zeros(episodes).index_add_(
        0, demonstrations["episode"], demonstrations["next", "reward"].reshape(-1).double())
    return returns, save_demonstrations(demonstrations, Path(run_dir) / DEMONSTRATIONS)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(
        prog="python -m deeprl.evaluate",
        description="Replay a run's latest checkpoint greedily and print the mean return.",  # __doc__ is RST
    )
    parser.add_argument("run_dir", help="a run directory written by deeprl.train")
    parser.add_argument("--episodes", type=integer(1), default=20, help="greedy episodes (default 20)")
    parser.add_argument("--seed", type=integer(0, 2**31 - 1), default=None,
                        help="env seed (default: the run's eval seed)")
    parser.add_argument("--record", action="store_true",
                        help="also write the episodes as demonstrations, to RUN_DIR/demonstrations (for imitation)")
    add_run_directory_flags(parser)
    args = parser.parse_args(argv)
    run = record_run if args.record else evaluate_run
    try:
        run_config(args.run_dir, trust_run_code=args.trust_run_code)  # the directory and its config, before torch loads
        returns = run(args.run_dir, args.episodes, seed=args.seed, trust_run_code=args.trust_run_code,
                      load_unverified=args.load_unverified)
    except ConfigError as err:
        print(f"deeprl: error: {err}", file=sys.stderr)
        sys.exit(2)
    if args.record:
        returns, where = returns
        print(f"demonstrations: {where} ({returns.numel()} episodes; python -m deeprl.train algo=behaviour_cloning "
              f"algo.demonstrations={where} ...)")
    returns = returns.double()
    print(
        f"{args.run_dir}: mean return {returns.mean():.2f} ± {returns.std(unbiased=False):.2f} "
        f"over {returns.numel()} greedy episodes (min {returns.min():.2f}, max {returns.max():.2f})"
    )


if __name__ == "__main__":
    main()
