"""deeprl: deep reinforcement learning built from TorchRL parts.

Python API (the CLI is ``python -m deeprl.train`` and ``python -m deeprl.evaluate``;
the modules of those names shadow attributes, hence ``learn`` and ``evaluate_run``)::

    import deeprl
    summary = deeprl.learn("dqn", env="cartpole", network=MyQNet, overrides=["total_frames=20000"])
    returns = deeprl.evaluate_run(summary["run_dir"], episodes=20)
    agent = deeprl.load(summary["run_dir"])           # the trained policy, in your code
    action = agent.act(observation)                    # greedy; deterministic=False samples
    mean, std = deeprl.evaluate_policy(agent, gymnasium.make("CartPole-v1"), episodes=10)
"""

import logging
import sys

if sys.argv[:1] == ["-m"]:  # ``python -m deeprl.<command>`` while Python finds the module: a signal from here is one line
    from deeprl.run.signals import exit_quietly_while_starting

    exit_quietly_while_starting()

from deeprl.config import ConfigError  # noqa: E402

# TorchRL's env libraries import PyOpenGL when MUJOCO_GL is set (deeprl sets it for MuJoCo's videos),
# and PyOpenGL says at INFO level that its optional C accelerator is missing: under Hydra's logging
# that is a "[HYDRA] No OpenGL_accelerate module loaded" line at the top of every run's output.
logging.getLogger("OpenGL.acceleratesupport").setLevel(logging.WARNING)

__version__ = "0.1.0"
__all__ = ["learn", "evaluate_run", "load", "evaluate_policy", "make_env", "make_mdp", "ConfigError", "__version__"]

# Imported on first use: `import deeprl` (and the CLI's config errors) need neither torch nor
# torchrl, and `python -m deeprl.evaluate` does not find itself half-imported.
_LAZY = {"learn": "deeprl.api", "evaluate_run": "deeprl.evaluate", "load": "deeprl.agent", "evaluate_policy": "deeprl.agent",
         "make_env": "deeprl.envs", "make_mdp": "deeprl.envs"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'deeprl' has no attribute {name!r}")
