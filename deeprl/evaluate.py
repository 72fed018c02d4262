"""``python -m deeprl.evaluate <run dir> [--episodes N] [--seed S]``: replay a run's latest
checkpoint greedily and print the mean return."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from deeprl.algos import catalogue
from deeprl.config import ConfigError, apply_threads, load_run_config, resolve_device
from deeprl.config.arguments import OneLineParser, integer
from deeprl.config.files import TRUST_FLAG, UNVERIFIED_FLAG, check_run_code
from deeprl.config.validation import algorithm

if TYPE_CHECKING:
    import torch


def evaluate_run(run_dir: str | Path, episodes: int = 20, network=None, seed: int | None = None, *,
                 trust_run_code: bool = False, load_unverified: bool = False) -> torch.Tensor:
    """Greedy returns of ``episodes`` episodes of the latest checkpoint in ``run_dir``.

    ``network`` is needed only for runs trained with a Python-API network (as given to ``learn``).
    A run directory may come from anyone: its config runs only the networks deeprl ships unless
    ``trust_run_code``, and a checkpoint without file digests loads only with ``load_unverified``.
    """
    # torch and torchrl here, not at the top: --help and a bad argument answer without them
    import torch
    from torchrl.checkpoint import Checkpoint

    from deeprl.checkpoints import newest_verified
    from deeprl.config.files import CHECKPOINT_DIR
    from deeprl.envs import env_checkpoint_components, freeze_observation_statistics, make_env
    from deeprl.envs.from_config import evaluation_env_kwargs
    from deeprl.evaluation import evaluate_policy
    from deeprl.seeding import seed_everything

    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes: expected an integer >= 1, got {episodes!r}")
    cfg = load_run_config(run_dir, key="run_dir", trust_run_code=True)  # read only: checked below
    if cfg.network.get("_python_api_") and network is None:
        raise ConfigError(
            f"network: this run used a Python-API network ({cfg.network._target_}); "
            "evaluate it with deeprl.evaluate_run(run_dir, network=...)"
        )
    if not trust_run_code:
        check_run_code(cfg, run_dir, "run_dir", networks_given=network is not None)
    path = newest_verified(Path(run_dir) / CHECKPOINT_DIR, "run_dir", load_unverified=load_unverified)
    seed = cfg.seed + cfg.eval.seed_offset if seed is None else seed
    apply_threads(cfg.get("threads", "auto"))  # runs from before the threads key have none
    seed_everything(seed)
    device = resolve_device(cfg.device if cfg.device != "cuda" or torch.cuda.is_available() else "cpu")
    env = make_env(cfg.env.name, episodes, device, seed=seed, **evaluation_env_kwargs(cfg.env))
    agent = algorithm(cfg.algo.name, catalogue())(cfg, env, network)
    # the env's own state too: a normalising env's observation statistics, frozen after loading
    policy, components = agent.eval_policy(), {**agent.eval_components(), **env_checkpoint_components(env)}
    Checkpoint(**components).load(path, components=set(components), map_location=device)
    freeze_observation_statistics(env)
    return evaluate_policy(env, policy, int(cfg.env.get("max_episode_steps", 10_000)))


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(
        prog="python -m deeprl.evaluate",
        description="Replay a run's latest checkpoint greedily and print the mean return.",  # __doc__ is RST
    )
    parser.add_argument("run_dir", help="a run directory written by deeprl.train")
    parser.add_argument("--episodes", type=integer(1), default=20, help="greedy episodes (default 20)")
    parser.add_argument("--seed", type=integer(0, 2**31 - 1), default=None,
                        help="env seed (default: the run's eval seed)")
    parser.add_argument(TRUST_FLAG, action="store_true",
                        help="build the networks the run's config names even when deeprl does not ship them "
                             "(their code runs: only for a run directory you trust)")
    parser.add_argument(UNVERIFIED_FLAG, action="store_true",
                        help="load a checkpoint without file digests (written before deeprl recorded them)")
    args = parser.parse_args(argv)
    try:
        returns = evaluate_run(args.run_dir, args.episodes, seed=args.seed, trust_run_code=args.trust_run_code,
                               load_unverified=args.load_unverified).double()
    except ConfigError as err:
        print(f"deeprl: error: {err}", file=sys.stderr)
        sys.exit(2)
    print(
        f"{args.run_dir}: mean return {returns.mean():.2f} ± {returns.std(unbiased=False):.2f} "
        f"over {returns.numel()} greedy episodes (min {returns.min():.2f}, max {returns.max():.2f})"
    )


if __name__ == "__main__":
    main()
