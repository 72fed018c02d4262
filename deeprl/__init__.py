"""deeprl: deep reinforcement learning built from TorchRL parts.

Python API (the CLI is ``python -m deeprl.train`` and ``python -m deeprl.evaluate``;
the modules of those names shadow attributes, hence ``learn`` and ``evaluate_run``)::

    import deeprl
    summary = deeprl.learn("dqn", env="cartpole", network=MyQNet, overrides=["total_frames=20000"])
    returns = deeprl.evaluate_run(summary["run_dir"], episodes=20)
"""

from deeprl.api import learn
from deeprl.config import ConfigError
from deeprl.envs import make_env
from deeprl.evaluate import evaluate_run

__version__ = "0.1.0"
__all__ = ["learn", "evaluate_run", "make_env", "ConfigError", "__version__"]
