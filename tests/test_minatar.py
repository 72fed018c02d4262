"""The batched pixel games: each game's rules from a set-up state, sticky actions, batching equals
single copies, the spec checks, and the Gymnasium face."""

import gymnasium as gym
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from deeprl.envs import make_env
from deeprl.envs.minatar.breakout import Breakout
from deeprl.envs.minatar.catch import Catch
from deeprl.envs.minatar.games import GAMES, GYM_IDS

NONE, LEFT, RIGHT = 0, 1, 2


def step(env, action: int):
    out = env.step(TensorDict({"action": torch.tensor([action])}, batch_size=[1]))["next"]
    return out["reward"].item(), out["terminated"].item(), out["observation"][0]


def cell(obs, env, channel):
    """(row, col) of the one lit cell of ``channel``."""
    ys, xs = obs[env.channels.index(channel)].nonzero(as_tuple=True)
    assert len(ys) == 1
    return ys.item(), xs.item()


# ---- catch ------------------------------------------------------------------------------------

def test_catch_ball_falls_and_pays_one_when_caught():
    env = Catch(1, sticky=0.0)
    env.reset()
    env.ball_x[:] = 4
    env.paddle[:] = 2
    rewards = []
    for t in range(9):
        reward, terminated, obs = step(env, RIGHT if t < 2 else NONE)
        rewards.append(reward)
        assert cell(obs, env, "ball") == (t + 1, 4)
        assert terminated == (t == 8)
    assert rewards == [0.0] * 8 + [1.0] and cell(obs, env, "paddle") == (9, 4)


def test_catch_miss_pays_minus_one_and_the_edge_stops_the_paddle():
    env = Catch(1, sticky=0.0)
    env.reset()
    env.ball_x[:] = 9
    env.paddle[:] = 0
    for _ in range(8):
        reward, terminated, obs = step(env, LEFT)
        assert cell(obs, env, "paddle") == (9, 0) and reward == 0 and not terminated
    assert step(env, LEFT)[:2] == (-1.0, True)


# ---- breakout ---------------------------------------------------------------------------------

def _breakout(x, y, direction, paddle=5, bricks=True):
    env = Breakout(1, sticky=0.0)
    env.reset()
    env.ball_x[:], env.ball_y[:], env.dir[:], env.paddle[:] = x, y, direction, paddle
    env.last_x[:], env.last_y[:] = x, y
    if not bricks:
        env.bricks[:] = False
    return env


def test_breakout_starts_with_three_rows_of_bricks_and_the_ball_at_a_wall():
    env = Breakout(64, sticky=0.0)
    env.set_seed(0)
    obs = env.reset()["observation"]
    bricks = obs[:, env.channels.index("brick")]
    assert bricks[:, 1:4].all() and not bricks[:, [0, 4, 5, 6, 7, 8, 9]].any()
    assert set(env.ball_x.tolist()) == {0, 9} and (env.ball_y == 3).all()
    assert ((env.ball_x == 0) == (env.dir == 2)).all()  # heading down, away from its wall
    assert (env.paddle == 4).all()  # MinAtar's start column


def test_breakout_ball_bounces_off_the_side_walls_and_the_ceiling():
    env = _breakout(8, 6, 1, bricks=False)  # up-right towards the right wall
    step(env, NONE)
    assert (env.ball_x.item(), env.ball_y.item()) == (9, 5)
    step(env, NONE)  # would leave the grid: bounces to up-left
    assert (env.ball_x.item(), env.ball_y.item(), env.dir.item()) == (9, 4, 0)
    env = _breakout(3, 0, 0, bricks=False)  # up-left at the ceiling
    _, _, obs = step(env, NONE)
    assert (env.ball_x.item(), env.ball_y.item(), env.dir.item()) == (2, 0, 3)  # now down-left
    assert cell(obs, env, "trail") == (0, 3)  # the trail is the previous cell


def test_breakout_brick_breaks_scores_and_bounces_once_per_step():
    env = _breakout(4, 5, 1)  # up-right: (5, 4) -> (4, 5), then the brick row at 3
    assert step(env, NONE)[0] == 0.0
    reward, terminated, obs = step(env, NONE)
    assert reward == 1.0 and not terminated
    assert not env.bricks[0, 3, 6] and env.bricks.sum() == 29
    assert (env.ball_x.item(), env.ball_y.item(), env.dir.item()) == (6, 4, 2)  # stayed in row 4, now down-right
    assert not obs[env.channels.index("brick"), 3, 6]


def test_breakout_paddle_returns_the_ball_and_a_miss_ends_the_episode():
    env = _breakout(4, 8, 2, paddle=4)  # down-right, paddle under the ball's cell
    assert step(env, NONE)[:2] == (0.0, False)
    assert (env.ball_y.item(), env.dir.item()) == (8, 1)  # straight back: up-right
    env = _breakout(4, 8, 2, paddle=5)  # paddle where the ball arrives
    assert step(env, NONE)[:2] == (0.0, False)
    assert (env.ball_y.item(), env.dir.item()) == (8, 0)  # up-left
    env = _breakout(4, 8, 2, paddle=8)
    assert step(env, NONE)[:2] == (0.0, True)


def test_breakout_cleared_wall_comes_back_when_the_ball_reaches_the_bottom():
    env = _breakout(4, 8, 2, paddle=4, bricks=False)
    step(env, NONE)
    assert env.bricks[0, 1:4].all() and env.bricks.sum() == 30


# ---- every game -------------------------------------------------------------------------------

@pytest.mark.parametrize("game", sorted(GAMES))
def test_specs_and_shapes(game):
    env = make_env(game, num_envs=3, seed=0)
    check_env_specs(env)
    rollout = env.rollout(20, break_when_any_done=False)
    C = len(GAMES[game].channels)
    assert rollout["next", "observation"].shape == (3, 20, C, 10, 10)
    assert {"terminated", "truncated", "done"} <= set(env.full_done_spec.keys())


@pytest.mark.parametrize("game", sorted(GAMES))
def test_n_batched_games_equal_n_single_games_with_the_same_seeds(game):
    actions = torch.randint(0, len(GAMES[game].actions), (4, 120), generator=torch.Generator().manual_seed(0))

    def play(env, acts):
        td, frames = env.reset(), []
        for t in range(acts.shape[1]):
            td["action"] = acts[:, t]
            td, nxt = env.step_and_maybe_reset(td)
            frames.append(torch.cat([td["next", "observation"].flatten(1), td["next", "reward"], td["next", "done"]], -1))
            td = nxt
        return torch.stack(frames, 1)

    # a 50-step limit makes every game reset some copies inside the comparison
    batched = play(make_env(game, 4, seed=10, sticky=0.1, max_episode_steps=50), actions)
    singles = torch.cat([play(make_env(game, 1, seed=10 + i, sticky=0.1, max_episode_steps=50), actions[i:i + 1])
                         for i in range(4)])
    assert torch.equal(batched, singles)
    assert batched[..., -1].any()  # episodes ended (and restarted) inside the comparison


def test_sticky_actions_repeat_the_last_action_with_probability_p():
    env = Catch(20000, sticky=0.1)
    env.reset()
    env.last_action[:] = LEFT
    env.paddle[:] = 5
    env.step(TensorDict({"action": torch.full((20000,), RIGHT)}, batch_size=[20000]))
    repeated = (env.paddle == 4).float().mean().item()  # moved left: the sticky (previous) action
    assert abs(repeated - 0.1) < 0.01  # 0.1 +- 4.7 standard errors
    assert ((env.paddle == 4) | (env.paddle == 6)).all()
    assert (env.last_action[env.paddle == 4] == LEFT).all()


@pytest.mark.parametrize("game", sorted(GAMES))
def test_gymnasium_face_passes_check_env_and_renders(game):
    env = gym.make(GYM_IDS[game], render_mode="rgb_array")
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    assert (obs == again).all() and obs.shape == (len(GAMES[game].channels), 10, 10)
    frame = env.render()
    assert frame.shape == (160, 160, 3) and frame.dtype.name == "uint8" and frame.any()


# ---- freeway ----------------------------------------------------------------------------------

def _freeway():
    from deeprl.envs.minatar.freeway import Freeway

    env = Freeway(1, sticky=0.0)
    env.reset()
    env.car_x[:] = 5
    env.speed[:] = 5  # every car moves right once every 5 frames: column 4 is 25+ frames away
    env.car_timer[:] = 5
    return env


def test_freeway_chicken_moves_once_every_three_frames_and_a_crossing_scores():
    env = _freeway()
    env.move_timer[:] = 0
    positions, rewards = [], []
    for _ in range(27):
        reward, terminated, obs = step(env, 1)  # up
        positions.append(env.pos.item())
        rewards.append(reward)
    assert positions[:7] == [8, 8, 8, 7, 7, 7, 6]
    assert rewards.index(1.0) == 24 and positions[24] == 9  # nine moves up, then back at the bottom
    assert cell(obs, env, "chicken") == (9, 4)


def test_freeway_collision_pushes_the_chicken_back_to_the_bottom():
    env = _freeway()
    env.pos[:] = 5  # lane row 5 is car index 4
    env.move_timer[:] = 2  # cannot move this frame
    assert env.pos.item() == 5
    env.car_x[0, 4] = 3
    env.car_timer[0, 4] = 0  # the car moves into column 4 now
    step(env, 0)
    assert env.pos.item() == 9


def test_freeway_draws_speed_trails_and_ends_after_2500_frames():
    env = _freeway()
    _, _, obs = step(env, 0)
    assert obs[env.channels.index("car"), 1:9, 5].all()
    assert obs[env.channels.index("speed5"), 1:9, 4].all()  # the trail behind each right-moving car
    env.time_left[:] = 0
    assert step(env, 0)[1]


# ---- space invaders ---------------------------------------------------------------------------

def _invaders():
    from deeprl.envs.minatar.space_invaders import SpaceInvaders

    env = SpaceInvaders(1, sticky=0.0)
    env.reset()
    return env


def test_space_invaders_block_marches_turns_and_advances():
    env = _invaders()
    start = env.aliens.clone()
    env.move_timer[:] = 0
    step(env, 0)
    assert torch.equal(env.aliens[0], torch.roll(start[0], -1, 1))  # one column left
    env.aliens[:] = False
    env.aliens[0, 2, 0] = True
    env.move_timer[:] = 0
    env.alien_shot_timer[:] = 5
    step(env, 0)
    assert env.aliens[0, 3, 0] and env.aliens.sum() == 1 and env.alien_dir.item() == 1  # down, turned right


def test_space_invaders_nearest_alien_shoots_and_a_hit_ends_the_episode():
    env = _invaders()
    env.pos[:] = 0
    env.alien_shot_timer[:] = 0
    env.move_timer[:] = 5
    _, _, obs = step(env, 0)
    assert env.e_bullets[0, 3, 2] and env.e_bullets.sum() == 1  # lowest alien of the nearest column
    assert obs[env.channels.index("enemy_bullet"), 3, 2]
    env.e_bullets[:] = False
    env.e_bullets[0, 8, 0] = True
    env.alien_shot_timer[:] = 5
    assert step(env, 0)[1]  # the bullet falls onto the cannon


def test_space_invaders_bullets_kill_aliens_and_a_cleared_wave_comes_back_faster():
    env = _invaders()
    env.aliens[:] = False
    env.aliens[0, 6, 5] = True
    env.pos[:] = 5
    env.move_timer[:] = 20
    env.alien_shot_timer[:] = 20
    assert step(env, 3)[0] == 0.0  # fire: the bullet is at row 8 after moving
    rewards = [step(env, 0)[0] for _ in range(2)]
    assert rewards == [0.0, 1.0]
    assert env.aliens[0, 0:4, 2:8].all() and env.aliens.sum() == 24  # a new wave
    assert env.move_interval.item() == 11 and env.ramp.item() == 1


# ---- asterix ----------------------------------------------------------------------------------

def _asterix():
    env = GAMES["asterix"](1, "cpu", sticky=0.0)
    env.reset()
    return env


def test_asterix_spawns_every_ten_frames_at_a_wall_into_an_empty_lane():
    env = _asterix()
    for _ in range(10):
        step(env, 0)
    assert not env.present.any()
    _, _, obs = step(env, 0)  # the eleventh frame: the spawn timer reached 0
    lane = env.spawn_lane.item()
    assert env.present[0].tolist() == [j == lane for j in range(8)]
    wall = 0 if env.spawn_right.item() else 9
    assert env.entity_x[0, lane].item() == abs(wall - 1)  # the entities move on this frame too: one cell in
    kind = "gold" if env.gold[0, lane] else "enemy"
    assert cell(obs, env, kind) == (lane + 1, abs(wall - 1)) and cell(obs, env, "trail") == (lane + 1, wall)
    env.present[0] = True  # every lane full: the draws are made, nothing spawns
    env.spawn_timer[:] = 0
    step(env, 0)
    assert env.spawn_lane.item() == -1


def test_asterix_gold_pays_one_an_enemy_ends_the_episode_and_the_player_stays_in_the_lanes():
    env = _asterix()
    env.present[0, 4], env.gold[0, 4], env.entity_x[0, 4], env.rightward[0, 4] = True, True, 6, False
    env.spawn_timer[:], env.move_timer[:] = 50, 50
    reward, terminated, obs = step(env, 3)  # right, onto the gold in row 5
    assert (reward, terminated) == (1.0, False) and not env.present[0, 4]
    assert cell(obs, env, "player") == (5, 6)
    env = _asterix()
    env.spawn_timer[:] = 50
    for _ in range(6):
        step(env, 2)  # up, to row 1 and no further
    assert env.y.item() == 1


def test_asterix_an_enemy_that_reaches_the_player_ends_the_episode():
    env = _asterix()
    env.present[0, 4], env.gold[0, 4], env.entity_x[0, 4], env.rightward[0, 4] = True, False, 4, True
    env.spawn_timer[:], env.move_timer[:] = 50, 0
    reward, terminated, _ = step(env, 0)
    assert (reward, terminated) == (0.0, True)


def test_asterix_the_ramp_speeds_spawns_every_102_frames_and_moves_every_other_change():
    env = _asterix()
    changes = {102: (9, 5), 204: (8, 4), 306: (7, 4)}  # (spawn interval, move interval) from that frame on
    for frame in range(1, 307):
        env.present[:] = False  # nothing to meet: the clock alone
        step(env, 0)
        if frame + 1 in changes:
            assert (env.spawn_speed.item(), env.move_speed.item()) != changes[frame + 1], frame
        if frame in changes:
            assert (env.spawn_speed.item(), env.move_speed.item()) == changes[frame], frame


# ---- seaquest ---------------------------------------------------------------------------------

UP, EAST, DOWN, FIRE = 2, 3, 4, 5  # Seaquest's actions (its right is 3)


def _seaquest():
    env = GAMES["seaquest"](1, "cpu", sticky=0.0)
    env.reset()
    env.spawn_timer[:], env.diver_timer[:] = 500, 500  # nothing spawns unless a test says so
    return env


def test_seaquest_surfacing_without_a_diver_ends_and_oxygen_runs_out_below():
    env = _seaquest()
    assert step(env, DOWN)[1] is False and env.oxygen.item() == 199
    assert step(env, UP)[1] is True  # back at the surface with no diver
    env = _seaquest()
    step(env, DOWN)
    ends = [step(env, 0)[1] for _ in range(200)]
    assert ends.index(True) == 199  # 200 frames of oxygen: the check at 0 comes on the next frame


def test_seaquest_a_torpedo_destroys_a_shark_and_six_divers_pay_the_oxygen_left():
    env = _seaquest()
    step(env, DOWN)
    step(env, EAST)  # faces right, at (1, 6)
    env.sharks.append(torch.tensor([True]), x=torch.tensor([8]), y=torch.tensor([1]), right=torch.tensor([0]),
                      timer=torch.tensor([50]))
    rewards = [step(env, FIRE)[0], step(env, 0)[0]]
    assert rewards == [0.0, 1.0] and not env.sharks.alive.any()  # the torpedo reaches (1, 8) on the second frame
    env.divers_held[:], env.oxygen[:] = 6, 101
    reward, terminated, obs = step(env, UP)
    assert (reward, terminated) == (5.0, False)  # 100 frames of oxygen left x 10 / 200
    assert env.divers_held.item() == -1 and env.oxygen.item() == 200 and env.spawn_speed.item() == 19
    assert obs[env.channels.index("oxygen_guage"), 9].all() and not obs[env.channels.index("diver_guage")].any()


def test_seaquest_enemy_submarines_fire_every_ten_frames_and_picked_up_divers_fill_the_guage():
    env = _seaquest()
    step(env, DOWN)
    env.subs.append(torch.tensor([True]), x=torch.tensor([0]), y=torch.tensor([4]), right=torch.tensor([1]),
                    timer=torch.tensor([50]), shot=torch.tensor([0]))
    _, _, obs = step(env, 0)
    assert cell(obs, env, "enemy_bullet") == (4, 1) and env.subs.shot[0, 0].item() == 10
    env.swimmers.append(torch.tensor([True]), x=torch.tensor([5]), y=torch.tensor([1]), right=torch.tensor([1]),
                        timer=torch.tensor([3]))
    _, _, obs = step(env, 0)
    assert env.divers_held.item() == 1 and not env.swimmers.alive.any()
    assert cell(obs, env, "diver_guage") == (9, 8)


# ---- CNN torsos -------------------------------------------------------------------------------

@pytest.mark.slow
def test_pixel_envs_default_to_the_minatar_cnn_and_network_overrides_it():
    from deeprl.train import resolve_config

    assert resolve_config(["env=breakout"]).network._target_ == "deeprl.nets.MinAtarCNN"  # DQN
    for algo in ("ppo", "a2c", "reinforce"):  # the policy-gradient family learns faster with the MLP
        assert resolve_config([f"algo={algo}", "env=breakout"]).network._target_ == "deeprl.nets.MLP"
    assert resolve_config(["algo=ppo", "env=breakout", "network=minatar_cnn"]).network._target_ == "deeprl.nets.MinAtarCNN"
    assert dict(resolve_config(["algo=ppo", "env=breakout", "network=minatar_cnn"]).network) == dict(
        resolve_config(["env=breakout"]).network)  # nothing of the tuned PPO config leaks into it
    assert resolve_config(["env=breakout", "network=nature_cnn"]).network._target_ == "deeprl.nets.NatureCNN"
    assert resolve_config(["env=breakout", "network=mlp"]).network._target_ == "deeprl.nets.MLP"
    assert resolve_config(["env=cartpole"]).network._target_ == "deeprl.nets.MLP"


def test_cnn_shapes():
    from deeprl.nets import MinAtarCNN, NatureCNN, build_network

    net = build_network({"_target_": "deeprl.nets.MinAtarCNN"}, (4, 10, 10), 3, "Q-network")
    assert isinstance(net, MinAtarCNN) and net.conv[0].out_channels == 16 and net.head[0].out_features == 128
    assert net(torch.zeros(5, 4, 10, 10, dtype=torch.bool)).shape == (5, 3)
    nature = NatureCNN((4, 84, 84), 6)
    assert nature.head[0].in_features == 64 * 7 * 7
    assert nature(torch.full((2, 4, 84, 84), 255, dtype=torch.uint8)).shape == (2, 6)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_agents_train_on_a_pixel_game_with_the_cnn(tmp_path, algo):
    import deeprl

    tiny = ["total_frames=512", "env.num_envs=4", "algo.frames_per_batch=128", "eval.episodes=2",
            "eval.interval_frames=256", "checkpoint.interval_frames=256", "progress=off"]
    tiny += ["algo.warmup_frames=128", "algo.batch_size=32"] if algo == "dqn" else ["algo.minibatch_size=64"]
    summary = deeprl.learn(algo, "catch", overrides=[*tiny, "network=minatar_cnn"], run_dir=tmp_path / "run")
    assert "deeprl.nets.MinAtarCNN" in (tmp_path / "run" / "config.yaml").read_text()
    assert summary["frames"] == 512 and summary["eval_episodes"] == 2
    assert -1.0 <= summary["eval_return_mean"] <= 1.0


def test_stacked_frames_come_out_in_order_and_restart_at_episode_boundaries_in_the_replay_buffer():
    """Catch's ball falls one row per step, so its row in each stacked frame is that frame's time
    in the episode: every stored stack must read (t-3, t-2, t-1, t) clipped at the episode's first
    frame, in observation and in next observation, across partial resets of 8 copies."""
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer
    from torchrl.envs.utils import RandomPolicy

    env = make_env("catch", 8, seed=0, sticky=0.0, frame_stack=4)
    collector = Collector(env, RandomPolicy(env.action_spec), frames_per_batch=160, total_frames=320)
    buffer = ReplayBuffer(storage=LazyTensorStorage(1000), batch_size=320)
    for data in collector:
        buffer.extend(data.reshape(-1))
    collector.shutdown()
    sample = buffer.sample()

    def ball_rows(stack):  # [B, 4 * 2, 10, 10] -> [B, 4] ball row of each frame, oldest first
        return stack[:, 1::2].flatten(-2).float().argmax(-1) // 10

    t = sample["step_count"].squeeze(-1)  # steps taken in the episode before this observation
    expected = (t.unsqueeze(-1) + torch.arange(-3, 1)).clamp_min(0)
    assert torch.equal(ball_rows(sample["observation"]), expected)
    assert torch.equal(ball_rows(sample["next", "observation"]), (t.unsqueeze(-1) + torch.arange(-2, 2)).clamp_min(0))
    assert (t == 0).sum() > 8 and sample["next", "done"].any()  # episodes started and ended in the data


@pytest.mark.parametrize("env, video", [("catch", "true"), ("cartpole", "true"), ("catch", "false")])
def test_evaluation_videos_land_in_tensorboard_and_the_run_directory(tmp_path, env, video):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    import deeprl

    tiny = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.minibatch_size=32",
            "eval.episodes=2", "eval.interval_frames=128", "eval.video_every=1", f"eval.video={video}", "progress=off"]
    deeprl.learn("ppo", env, overrides=tiny, run_dir=tmp_path / "run")
    gifs = sorted((tmp_path / "run" / "videos").glob("*.gif")) if video == "true" else []
    acc = EventAccumulator(str(tmp_path / "run" / "tb"), size_guidance={"images": 0})
    acc.Reload()
    if video == "false":
        assert not (tmp_path / "run" / "videos").exists() and "eval/video" not in acc.Tags()["images"]
        return
    assert [g.name for g in gifs] == ["eval_video-128.gif", "eval_video-256.gif"]
    from PIL import Image

    assert Image.open(gifs[-1]).n_frames > 1
    assert len(acc.Images("eval/video")) >= 2


@pytest.mark.slow
def test_nature_cnn_on_a_10x10_game_is_one_clear_line(tmp_path):
    from conftest import run_cli

    proc = run_cli("deeprl.train", "env=breakout", "network=nature_cnn", f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "network: nature_cnn needs frames of at least 36x36 pixels" in proc.stderr


@pytest.mark.slow
def test_the_cli_run_uses_the_cnn_for_pixel_games(tmp_path):
    """The Hydra app composes from the command line itself: the pixel-game default must reach it."""
    from conftest import run_cli

    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=catch", "total_frames=128", "env.num_envs=2",
                   "algo.frames_per_batch=64", "algo.warmup_frames=64", "algo.batch_size=32", "eval.episodes=1",
                   "eval.video=false", f"hydra.run.dir={run_dir}", "progress=off")
    assert proc.returncode == 0, proc.stderr
    assert "_target_: deeprl.nets.MinAtarCNN" in (run_dir / "config.yaml").read_text()
