"""Atari through EnvPool (``env=atari env.backend=envpool``; the ``envpool`` extra), in TorchRL's
``MultiThreadedEnv``: every copy steps in EnvPool's C++ thread pool, with the preprocessing done
there too. The options below give the ale-py pipeline's preprocessing (:mod:`deeprl.envs.atari`):
up to 30 random no-ops at the start of an episode, frame skip 4 with the pixel-wise max of the last
two frames, 84x84 grayscale by area averaging, the last 4 frames stacked (at a game's start, the
first frame repeated), sticky actions, rewards clipped to their sign, the time limit counted per
game, and for the training env a lost life ends the episode while the game goes on (the ale-py
pipeline's :class:`~deeprl.envs.atari.EpisodicLife`). ``tests/test_atari.py`` compares the two
pipelines.

Two differences remain after a lost life, where the next episode begins inside a game: EnvPool
goes on at once with the frame stack as it was, while the ale-py pipeline plays one no-op, and
``CatFrames`` starts the stack over from one frame.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase, MultiThreadedEnv
from torchrl.envs.libs.gym import set_gym_backend

from deeprl.config import ConfigError


class EnvPoolAtari(MultiThreadedEnv):
    """TorchRL's ``MultiThreadedEnv`` with what deeprl's envs keep and it does not:

    - a lost life ends a training episode (``terminated``) and the game goes on, and a finished
      game is reset explicitly, as every other TorchRL env is. EnvPool's own ``episodic_life``
      can't do both: its explicit ``reset(env_ids)`` starts a new game even after a lost life
      (measured with EnvPool 1.2.5), and leaving the reset to its auto-reset (the wrapper's
      ``step_and_maybe_reset``) spends the next step on it. That step ignores the action and
      records a transition from the last observation of one episode to the first of the next,
      reward 0 and not done, which a replay buffer would learn from. So EnvPool plays whole games
      here, and this class reads the life count EnvPool reports to end the episodes.
    - rewards and done flags shaped ``[N, 1]``, like every deeprl env (the wrapper's are ``[N]``);
    - Gymnasium spaces: EnvPool 1.x builds Gymnasium envs, and the wrapper reads Gym's (its
      ``env_type="gym"`` and ``set_gym_backend("gym")``), which EnvPool 1.x no longer has.
    """

    step_and_maybe_reset = EnvBase.step_and_maybe_reset

    def __init__(self, num_envs: int, id: str, life_loss_terminal: bool, **kwargs):
        self.life_loss_terminal = life_loss_terminal
        self.lives_at_start = torch.zeros(num_envs, dtype=torch.int64)  # each copy's lives when its episode began
        self.lives = torch.zeros(num_envs, dtype=torch.int64)
        self.game_over = torch.ones(num_envs, dtype=torch.bool)  # a game ended (or its time ran out): a new one
        super().__init__(num_envs, id, **kwargs)

    def _build_env(self, env_name: str, num_workers: int, create_env_kwargs: dict | None):
        import envpool

        return envpool.make(task_id=env_name, env_type="gymnasium", num_envs=num_workers, **(create_env_kwargs or {}))

    def _make_specs(self, env) -> None:  # the wrapper's, under the Gymnasium backend
        with set_gym_backend("gymnasium"):
            self.action_spec = self._get_action_spec()
            output_spec = self._get_output_spec()
            self.observation_spec = output_spec["full_observation_spec"]
            self.reward_spec = output_spec["full_reward_spec"]
            self.done_spec = output_spec["full_done_spec"]

    def _get_reward_spec(self):
        return Unbounded(shape=(*self.batch_size, 1), device=self.device)

    def _get_done_spec(self):
        flag = Categorical(2, shape=(*self.batch_size, 1), dtype=torch.bool, device=self.device)
        return Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=self.batch_size,
                         device=self.device)

    def _reset(self, tensordict: TensorDictBase | None) -> TensorDictBase:
        """New games for the copies whose game ended; the copies that lost a life go on from where they are."""
        if tensordict is None or "_reset" not in tensordict.keys():  # all copies, a new game each
            chosen = new_game = torch.ones(self.batch_size, dtype=torch.bool)
        else:
            chosen = tensordict["_reset"].reshape(self.batch_size).cpu()
            new_game = chosen & self.game_over
        if new_game.any():
            observation, info = self._env.reset(new_game.nonzero().squeeze(-1).numpy())
            self.obs["observation"][new_game] = torch.as_tensor(observation).to(self.device)
            self.lives[new_game] = torch.as_tensor(info["lives"], dtype=torch.int64)
        self.lives_at_start[chosen] = self.lives[chosen]
        self.game_over[chosen] = False
        return self.obs.select("observation").clone().update(self.full_done_spec.zero())

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(self.action_key).cpu().numpy()
        observation, reward, terminated, truncated, info = self._env.step(action)
        terminated, truncated = torch.as_tensor(terminated), torch.as_tensor(truncated)
        self.game_over = terminated | truncated
        self.lives = torch.as_tensor(info["lives"], dtype=torch.int64)
        if self.life_loss_terminal:
            terminated = terminated | (self.lives < self.lives_at_start)
        self.obs = TensorDict({
            "observation": torch.as_tensor(observation),
            "reward": torch.as_tensor(reward, dtype=torch.float32).reshape(*self.batch_size, 1),
            "terminated": terminated.reshape(*self.batch_size, 1),
            "truncated": truncated.reshape(*self.batch_size, 1),
            "done": (terminated | truncated).reshape(*self.batch_size, 1),
        }, self.batch_size).to(self.device)
        return self.obs


def make_envpool_atari(num_envs: int, device: str, id: str, frame_skip: int, noop_max: int, frame_stack: int,
                       screen_size: int, sticky: float, life_loss_terminal: bool, max_episode_steps: int,
                       fire_reset: bool = False) -> EnvBase:
    try:
        import envpool  # noqa: F401
    except ImportError:
        raise ConfigError("env.backend: envpool needs EnvPool, which is not installed: pip install -e '.[envpool]'") from None
    options = dict(
        frame_skip=frame_skip, noop_max=noop_max, stack_num=frame_stack, repeat_action_probability=sticky,
        episodic_life=False,  # whole games: EnvPoolAtari ends the training episodes at a lost life
        img_height=screen_size, img_width=screen_size, gray_scale=True, use_inter_area_resize=True,
        reward_clip=True, max_episode_steps=max_episode_steps,
        use_fire_reset=fire_reset,  # FIRE as a game starts, where the game has it (the ale-py pipeline's FireOnReset)
        full_action_space=False,  # ALE v5's default: the game's minimal action set
        max_num_players=1,
    )
    # "ALE/Breakout-v5" -> EnvPool's "Breakout-v5" (MultiThreadedEnv drops the prefix)
    return EnvPoolAtari(num_envs, id, life_loss_terminal, create_env_kwargs=options, device=device)


__all__ = ["EnvPoolAtari", "make_envpool_atari"]
