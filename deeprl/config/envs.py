"""The envs deeprl knows, each registered once here beside its keys.

A deep-RL env is its module (under ``deeprl/envs/``) and its keys dataclass here, registered by
:func:`env` on that dataclass: the builder and video-frame functions by import path, its action
kind and its family. Hydra composes ``env=<name>`` from the dataclass, ``make_env`` reads its
defaults and imports its builder, validation reads its actions (``ENV_KEYS``, ``PIXEL_ENVS`` and
``COURSE_ENVS`` are read off :data:`ENVS`). A course MDP's keys are its
``configs/env/<name>.yaml``, typed by their values there, their ranges checked by the MDP's
builder with the checks in :mod:`deeprl.config.course`, which validation runs too; it is
registered in ``COURSE`` below. Here, not beside the env code, because ``deeprl.envs`` imports
torch and TorchRL, and a config is validated without them."""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Callable

from omegaconf import OmegaConf

from deeprl.config.files import CONFIG_DIR
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, MAYBE_FLOAT, UNIT, Rule, error_line, key, key_defaults, key_rules

MAYBE_STR = Rule("str_or_null")

ENV_SHARED_KEYS = ("name", "num_envs", "solved_return")


@dataclass(frozen=True)
class EnvEntry:
    """What deeprl knows of env ``name`` before building it.

    ``build`` and ``frames`` are ``"module:function"`` paths, imported when the env is built (the
    config layer imports no torch). By ``family``, ``build`` is:

    - ``"vector"``: ``(num_envs, device, **its keys) -> (TorchRL env, time limit or None)``;
    - ``"pixel"``: a :class:`~deeprl.envs.minatar.GridGame` (``make_env`` stacks its frames; the
      algorithm's ``pixel_network`` is the default network);
    - ``"course"``: the :class:`~deeprl.envs.mdp.TabularMDP` builder (``make_env`` samples it in a
      ``TabularEnv``; only the course envs take tabular algorithms).

    ``frames``: ``(env config, evaluation env) -> (one copy's observation -> RGB frame) or None``,
    for evaluation videos (None: no videos)."""

    name: str
    keys: type | None  # the env.* keys dataclass; None: a course MDP's configs/env/<name>.yaml
    build: str
    actions: str | None = "discrete"  # or "continuous": validation refuses an algorithm that lacks them; None:
    # read off the env's spaces as it is built (env=gym), and refused there (deeprl.envs.spaces)
    family: str = "vector"
    frames: str | None = None
    torch_batched: bool = False  # a vector env that is one of deeprl's torch envs (deeprl.envs.batched.BatchedEnv)

    @property
    def batched(self) -> bool:
        """One of deeprl's torch envs, whose copies step in tensor ops (every pixel game and course MDP):
        what ``collector.backend=preallocated`` steps."""
        return self.torch_batched or self.family in ("pixel", "course")

    def load(self, what: str = "build") -> Callable:
        """The function (or class) ``build`` or ``frames`` names, imported."""
        module, _, name = getattr(self, what).partition(":")
        return getattr(importlib.import_module(module), name)


ENVS: dict[str, EnvEntry] = {}
ENV_KEYS: dict[str, type] = {}  # the envs with a keys dataclass (every one but the course MDPs): Hydra's env options


def env(build: str, actions: str | None = "discrete", family: str = "vector", frames: str | None = None,
        torch_batched: bool = False):
    """Register the keys dataclass it decorates as the env its ``name`` key's default names."""

    def register(keys: type) -> type:
        name = key_defaults(keys)["name"]
        ENVS[name] = EnvEntry(name, keys, build, actions, family, frames, torch_batched)
        ENV_KEYS[name] = keys
        return keys

    return register


@env("deeprl.envs.cartpole:build", frames="deeprl.envs.render:cartpole_frames", torch_batched=True)
@dataclass
class CartPoleKeys:
    """CartPole-v1 in torch, batched (deeprl/envs/cartpole.py): Gymnasium's dynamics, all copies in one
    tensor op. +1 per step, terminated when the pole falls or the cart leaves the track, truncated at
    max_episode_steps. env=cartpole_gym runs Gymnasium's own CartPole-v1 instead."""

    name: str = key("cartpole", Rule("str"), "the env")
    num_envs: int = key(8, INT(1), "parallel envs stepped as one batch (tuned/<algo>-cartpole.yaml may change it)")
    max_episode_steps: int = key(500, INT(1), "truncation")
    solved_return: float = key(475, FLOAT(), "the mean greedy return that solves CartPole-v1")
    velocities: bool = key(True, BOOL, "false: observe [x, theta] alone, without the velocities (partially "
                                       "observed: a policy needs memory; rl-zoo's CartPoleNoVel)")


@env("deeprl.envs:build_cartpole_gym", frames="deeprl.envs.render:cartpole_frames")
@dataclass
class CartPoleGymKeys(CartPoleKeys):
    """Gymnasium's CartPole-v1 through a SyncVectorEnv (one Python env per copy): the reference the
    torch CartPole (env=cartpole) is tested against. Same rewards, terminations and truncation."""

    name: str = key("cartpole_gym", Rule("str"), "the env")


@env("deeprl.envs.memory:build", torch_batched=True)
@dataclass
class MemoryKeys:
    """A memory task in torch, batched (deeprl/envs/memory.py): a cue (left or right) on the first
    observation, ``delay`` blank ones, then a choice: +1 for naming the cue, -1 otherwise. A policy of
    the observation alone scores 0 on average; one that remembers, 1."""

    name: str = key("memory", Rule("str"), "the env")
    num_envs: int = key(8, INT(1), "parallel envs stepped as one batch")
    delay: int = key(8, INT(0), "blank steps between the cue and the choice (0: the cue is in view at the choice)")
    solved_return: float = key(0.9, FLOAT(), "the mean greedy return that counts as solved (95% right choices; "
                                             "the best is 1, a memoryless policy's expectation 0)")


@env("deeprl.envs.pendulum:build", "continuous", frames="deeprl.envs.render:pendulum_frames", torch_batched=True)
@dataclass
class PendulumKeys:
    """Pendulum-v1 in torch, batched (deeprl/envs/pendulum.py): swing the rod up and hold it, a torque
    in [-max_torque, max_torque]; reward -(theta^2 + 0.1 theta_dot^2 + 0.001 u^2), never terminated,
    truncated at max_episode_steps. env=pendulum_gym runs Gymnasium's own Pendulum-v1 instead."""

    name: str = key("pendulum", Rule("str"), "the env")
    num_envs: int = key(8, INT(1), "parallel envs stepped as one batch")
    max_episode_steps: int = key(200, INT(1), "truncation")
    solved_return: float = key(-200.0, FLOAT(), "the mean greedy return that counts as solved (the best is 0)")
    g: float = key(10.0, FLOAT(0.0, low_open=True), "gravity, m/s^2")
    max_torque: float = key(2.0, FLOAT(0.0, low_open=True), "the action bound: torques in [-max_torque, max_torque]")


@env("deeprl.envs:build_pendulum_gym", "continuous", frames="deeprl.envs.render:pendulum_frames")
@dataclass
class PendulumGymKeys:
    """Gymnasium's Pendulum-v1 through a SyncVectorEnv: the reference the torch pendulum is tested against."""

    name: str = key("pendulum_gym", Rule("str"), "the env")
    num_envs: int = key(8, INT(1), "parallel envs stepped as one batch")
    max_episode_steps: int = key(200, INT(1), "truncation")
    solved_return: float = key(-200.0, FLOAT(), "the mean greedy return that counts as solved (the best is 0)")


@dataclass
class PixelGameKeys:
    """A MinAtar-rule game in torch (deeprl/envs/minatar/): observations [N, C, 10, 10], batched."""

    name: str = key("breakout", Rule("str"), "the game")
    num_envs: int = key(16, INT(1), "parallel envs stepped as one batch")
    max_episode_steps: int = key(1000, INT(1), "truncation (MinAtar sets none; a long game is cut here)")
    solved_return: float | None = key(None, MAYBE_FLOAT, "the mean greedy return that counts as solved (null: none)")
    sticky: float = key(0.1, UNIT, "MinAtar's sticky-action probability")
    frame_stack: int = key(1, INT(1), ">1: the last k frames stacked along channels, [N, k * C, 10, 10]")


@env("deeprl.envs.minatar.catch:Catch", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class CatchKeys(PixelGameKeys):
    """Catch on a 10x10 grid: catch the falling ball, +1 or -1, 9 steps; observations [N, 2, 10, 10]
    (paddle, ball); actions none/left/right. The quickest pixel game."""

    name: str = key("catch", Rule("str"), "the game")
    max_episode_steps: int = key(100, INT(1), "truncation")
    solved_return: float | None = key(0.9, MAYBE_FLOAT, "a perfect policy scores 1; random play about -0.6")
    sticky: float = key(0.0, UNIT, "Catch is deterministic given the ball's column; no sticky actions")


@env("deeprl.envs.minatar.breakout:Breakout", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class BreakoutKeys(PixelGameKeys):
    """MinAtar Breakout: observations [N, 4, 10, 10] (paddle, ball, trail, brick), actions
    none/left/right, +1 per brick, terminated when the ball is lost."""


@env("deeprl.envs.minatar.freeway:Freeway", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class FreewayKeys(PixelGameKeys):
    """MinAtar Freeway: observations [N, 7, 10, 10] (chicken, car, five speed trails), actions
    none/up/down, +1 per crossing; the game ends after 2,500 frames."""

    name: str = key("freeway", Rule("str"), "the game")
    max_episode_steps: int = key(3000, INT(1), "truncation; the game itself terminates at 2,500 frames")


@env("deeprl.envs.minatar.space_invaders:SpaceInvaders", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class SpaceInvadersKeys(PixelGameKeys):
    """MinAtar Space Invaders: observations [N, 6, 10, 10] (cannon, alien, alien_left, alien_right,
    friendly_bullet, enemy_bullet), actions none/left/right/fire, +1 per alien; aliens march faster
    with each cleared wave."""

    name: str = key("space_invaders", Rule("str"), "the game")


@env("deeprl.envs.minatar.asterix:Asterix", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class AsterixKeys(PixelGameKeys):
    """MinAtar Asterix: observations [N, 4, 10, 10] (player, enemy, trail, gold), actions
    none/left/up/right/down, +1 per gold, terminated by an enemy; spawns and moves speed up every 100 frames."""

    name: str = key("asterix", Rule("str"), "the game")


@env("deeprl.envs.minatar.seaquest:Seaquest", family="pixel", frames="deeprl.envs.render:pixel_frames")
@dataclass
class SeaquestKeys(PixelGameKeys):
    """MinAtar Seaquest: observations [N, 10, 10, 10] (sub_front, sub_back, friendly_bullet, trail,
    enemy_bullet, enemy_fish, enemy_sub, oxygen_guage, diver_guage, diver), actions
    none/left/up/right/down/fire, +1 per enemy and a bonus for surfacing with 6 divers; ends on contact,
    without oxygen, or surfacing with no diver."""

    name: str = key("seaquest", Rule("str"), "the game")


@env("deeprl.envs:build_atari", frames="deeprl.envs.render:atari_frames")
@dataclass
class AtariKeys:
    """Atari 2600 through ale-py (pip install -e ".[atari]"; deeprl/envs/atari.py) or EnvPool (".[envpool]";
    deeprl/envs/envpool.py) with the standard DQN preprocessing: no-op starts, frame skip 4 with
    max-pooling, grayscale 84x84, 4 stacked frames, rewards clipped to their sign, a lost life ends
    the training episode and the game goes on (not in evaluation)."""

    name: str = key("atari", Rule("str"), "the env")
    id: str = key("ALE/Pong-v5", Rule("str"), "any ALE id: ALE/Breakout-v5, ALE/SpaceInvaders-v5, ...")
    num_envs: int = key(8, INT(1), "parallel emulators")
    backend: str = key("ale_py", CHOICE("ale_py", "envpool"),
                       "ale_py: Gymnasium's ALE envs with TorchRL transforms; envpool: EnvPool's C++ thread pool")
    max_episode_steps: int = key(27_000, INT(1), "agent steps per game (108,000 frames, 30 minutes of play): truncation")
    solved_return: float | None = key(None, MAYBE_FLOAT, "the mean greedy return that counts as solved (null: none)")
    frame_skip: int = key(4, INT(1), "emulator frames per agent step (max-pooled over the last two)")
    noop_max: int = key(30, INT(0), "random no-op actions at the start of an episode, at most")
    frame_stack: int = key(4, INT(1), "stacked frames per observation")
    screen_size: int = key(84, INT(36), "the square observation's side, in pixels")
    sticky: float = key(0.25, UNIT, "ALE v5's repeat_action_probability (Machado et al. 2018)")
    life_loss_terminal: bool = key(True, BOOL, "a lost life ends the training episode, the game goes on (training env only)")
    fire_reset: bool = key(True, BOOL, "press FIRE as a game starts where the game's action 1 is FIRE (Breakout, Pong, ...): "
                                       "SB3's FireResetEnv, EnvPool's use_fire_reset; else a young greedy policy that never "
                                       "fires plays the whole time limit without a ball")
    parallel: bool = key(False, BOOL, "true: the training copies step in a TorchRL ParallelEnv, one process each; "
                                      "false: a SerialEnv, one after another in the run's process")


@env("deeprl.envs.mujoco:build", "continuous", frames="deeprl.envs.mujoco:frame_function")
@dataclass
class MujocoKeys:
    """A Gymnasium MuJoCo task (pip install -e ".[mujoco]"; deeprl/envs/mujoco.py), its copies in a
    SyncVectorEnv, float32 observations; optional running observation normalisation (its statistics
    in every checkpoint) and a reward scale for the learner (returns stay in the task's units)."""

    name: str = key("mujoco", Rule("str"), "the env")
    id: str = key("HalfCheetah-v5", Rule("str"), "any Gymnasium MuJoCo id: HalfCheetah-v5, Hopper-v5, Ant-v5, ...")
    num_envs: int = key(1, INT(1), "copies stepped one after another in a SyncVectorEnv")
    max_episode_steps: int = key(1000, INT(1), "Gymnasium's TimeLimit: truncation")
    solved_return: float | None = key(None, MAYBE_FLOAT, "the mean greedy return that counts as solved (null: none)")
    normalize_observations: bool = key(False, BOOL, "standardise observations by running statistics (TorchRL VecNormV2)")
    reward_scale: float = key(1.0, FLOAT(0.0, low_open=True), "the learner's reward is the task's times this")


@env("deeprl.envs.gym_env:build", actions=None)
@dataclass
class GymKeys:
    """Any Gymnasium env (deeprl/envs/gym_env.py): a registered id (``env.id``), or your own env's
    factory (``env.make``). Its copies step in a Gymnasium vector env through TorchRL's GymWrapper;
    what each algorithm takes is read off its spaces as it is built (docs: "Your own environment")."""

    name: str = key("gym", Rule("str"), "the env")
    id: str | None = key(None, MAYBE_STR, "a registered Gymnasium id: Acrobot-v1, LunarLander-v3, ... (null: env.make)")
    make: str | None = key(None, MAYBE_STR, "module:function, or module:Class, that returns a gymnasium.Env: your own env, "
                                           "called with env.kwargs (null: env.id). Code that runs: a run directory "
                                           "naming one needs --trust-run-code")
    kwargs: dict[str, Any] = key({}, Rule("mapping"), "keyword arguments of gym.make (or of env.make's function)")
    imports: str | None = key(None, MAYBE_STR, "modules to import first, separated by commas, which register their "
                                               "envs as they import (minigrid, ale_py, ...). Code that runs: a run "
                                               "directory naming one needs --trust-run-code")
    wrappers: str | None = key(None, MAYBE_STR, "module:Class of Gymnasium wrappers put around each copy, innermost first, "
                                                "separated by commas (minigrid.wrappers:FlatObsWrapper, as rl-zoo's "
                                                "env_wrapper). Code that runs: a run directory naming one needs "
                                                "--trust-run-code")
    num_envs: int = key(8, INT(1), "copies, stepped as one batch")
    vectorization: str = key("sync", CHOICE("sync", "async"),
                             "sync: the copies step one after another in the run's process (Gymnasium's SyncVectorEnv); "
                             "async: a subprocess each (AsyncVectorEnv), for envs whose step is slow")
    grayscale: bool = key(False, BOOL, "an image observation (H x W x C uint8) in one channel of gray (TorchRL GrayScale)")
    image_size: int | None = key(None, Rule("int_or_null", 1), "an image observation resized to this square side (TorchRL "
                                                                "Resize; null: as the env draws it)")
    frame_stack: int = key(1, INT(1), ">1: an image observation's last k frames stacked along its channels (TorchRL CatFrames)")
    normalize_observations: bool = key(False, BOOL, "standardise observations by running statistics (TorchRL VecNormV2; "
                                                    "in every checkpoint, and folded into deeprl.export and deeprl.load)")
    normalize_rewards: bool = key(False, BOOL, "the learner's reward divided by the running std of the discounted return "
                                               "(SB3's VecNormalize; in every checkpoint; returns stay in the task's units)")
    max_episode_steps: int | None = key(None, Rule("int_or_null", 1), "truncation (null: the env's spec's max_episode_steps; "
                                                                      "an env without one needs it)")
    solved_return: float | None = key(None, MAYBE_FLOAT, "the mean greedy return that counts as solved (null: the "
                                                         "spec's reward_threshold, or none where it has none)")


ENV_ENTRY_POINTS = "deeprl.envs"  # the entry-point group an installed package declares its envs in
BROKEN_ENVS: dict[str, str] = {}  # env= name -> why an installed package's entry point for it does not load


@functools.lru_cache(maxsize=1)  # once per process: the entry points are the installed packages'
def installed_envs() -> None:
    """Import the envs installed packages declare under :data:`ENV_ENTRY_POINTS` (``corridor =
    "my_package.envs:CorridorKeys"``): each module registers its keys dataclass with :func:`env` as it
    imports, and the entry point names that dataclass. One that does not load, or names another
    object, is left out with its reason in :data:`BROKEN_ENVS` (``env=<its name>`` says it in one line)."""
    for entry in entry_points(group=ENV_ENTRY_POINTS):
        where = f"the {ENV_ENTRY_POINTS} entry point {entry.name} = {entry.value!r}"
        try:
            keys = entry.load()
        except (Exception, SystemExit) as err:  # a package's import that fails, or exits, stops only env=<its name>
            BROKEN_ENVS[entry.name] = f"{where} does not load ({error_line(err)})"
            continue
        if ENV_KEYS.get(entry.name) is not keys:
            ENVS.pop(entry.name, None), ENV_KEYS.pop(entry.name, None)
            BROKEN_ENVS[entry.name] = (f"{where} is not a keys dataclass registered as env {entry.name!r} with "
                                       f"deeprl.config.envs.env (got {keys!r})")


# The course's MDPs: env name -> its builder in deeprl/envs/course.py (its keys: configs/env/<name>.yaml).
COURSE = {"gridworld": "gridworld_4x3", "chain": "chain", "five_state": "five_state", "recycling": "recycling_robot",
          "bandit10": "bandit", "frozenlake": "frozenlake", "cliffwalking": "cliffwalking", "taxi": "taxi",
          "three_policies": "three_policies", "goal_grid": "goal_grid", "pacman": "pacman"}
ENVS.update({name: EnvEntry(name, None, f"deeprl.envs.course:{builder}", family="course") for name, builder in COURSE.items()})

# deeprl's own families, read off the registry
PIXEL_ENVS = tuple(name for name, e in ENVS.items() if e.family == "pixel")
COURSE_ENVS = tuple(name for name, e in ENVS.items() if e.family == "course")


def env_defaults(name: str) -> dict[str, Any]:
    """The env's own parameters (its dataclass above, or a course MDP's ``configs/env/<name>.yaml``): the
    one definition of an env's defaults, read by ``make_env`` and composed by the CLI (``env=<name>``)
    alike. Excludes the keys every env shares (``name``, ``num_envs``, ``solved_return``)."""
    if name in ENV_KEYS:
        defaults = key_defaults(ENV_KEYS[name])
    else:
        path = CONFIG_DIR / "env" / f"{name}.yaml"
        if not path.is_file():
            return {}
        defaults = {k: OmegaConf.to_object(v) if OmegaConf.is_config(v) else v for k, v in OmegaConf.load(path).items()}
    return {k: v for k, v in defaults.items() if k not in ENV_SHARED_KEYS}


def env_rules(name: str) -> dict[str, Rule]:
    """The rules of ``env.*`` for env ``name`` (empty for an unknown env: validation names it)."""
    if name in ENV_KEYS:
        return key_rules(ENV_KEYS[name], "env.")
    if name not in COURSE_ENVS:
        return {}
    kinds = {bool: BOOL, int: INT(), float: FLOAT(), str: Rule("str")}
    rules = {"env.name": Rule("str"), "env.num_envs": INT(1), "env.max_episode_steps": INT(1), "env.solved_return": MAYBE_FLOAT}
    for k, value in env_defaults(name).items():
        rules.setdefault(f"env.{k}", kinds.get(type(value), Rule("any")))
    return rules


def env_family(name: str) -> str | None:
    """``"vector"``, ``"pixel"`` or ``"course"`` (:class:`EnvEntry`); None for an env not registered."""
    return ENVS[name].family if name in ENVS else None


def action_kind(name: str) -> str | None:
    """``"discrete"`` or ``"continuous"``: the actions of env ``name`` (None for an env deeprl does not
    ship). Validation refuses an algorithm whose actions an env does not have from this, before anything
    is built (tests/test_course_envs.py checks it against every env's action spec)."""
    return ENVS[name].actions if name in ENVS else None
