"""deeprl: deep reinforcement learning built from TorchRL parts.

Python API (the CLI is ``python -m deeprl.train``)::

    import deeprl
    summary = deeprl.learn("dqn", env="cartpole", network=MyQNet, overrides=["total_frames=20000"])
    returns = deeprl.evaluate(summary["run_dir"], episodes=20)
"""

from deeprl.api import evaluate, learn
from deeprl.config import ConfigError
from deeprl.envs import make_env

__version__ = "0.1.0"
__all__ = ["learn", "evaluate", "make_env", "ConfigError", "__version__"]
