"""The keys every run has, whatever its algorithm and env: seeding, devices, the budget, evaluation
and checkpoints. Read by ``deeprl.train``, the run's bookkeeping (``deeprl/run/``) and the loops."""

from __future__ import annotations

from dataclasses import dataclass, field

from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, Rule, key


@dataclass
class EvalKeys:
    episodes: int = key(20, INT(1), "greedy episodes on a separate env instance")
    interval_frames: int = key(10_000, INT(1), "frames between periodic evaluations")
    # at most 2**30, so that seed + seed_offset + the copy's index stays below NumPy's 2**32
    seed_offset: int = key(1_000_000, INT(0, 2**30), "eval env seed = seed + seed_offset, away from the training env's seeds")
    epsilon: float = key(0.0, UNIT, "the probability of a uniformly random action at each evaluation step (0: greedy; "
                                    "Mnih et al. 2015 evaluate Atari with 0.05, and tuned/*-atari.yaml do: a greedy "
                                    "policy can stall a game for its whole time limit)")
    stop_on_solve: bool = key(False, BOOL, ("stop training once a periodic evaluation reaches env.solved_return "
                                                "and a second one on fresh episodes confirms it"))
    video: bool = key(True, BOOL, "eval/video (and videos/*.gif): one evaluation episode, for pixel envs and CartPole")
    video_every: int = key(5, INT(0), "... at the end of a run and every this many evaluations (0: only at the end)")


@dataclass
class CheckpointKeys:
    interval_frames: int = key(10_000, INT(1), "frames between checkpoints")
    keep_last: int = key(2, INT(1), "checkpoints kept on disk")
    replay_buffer: bool = key(True, BOOL, "save the replay buffer too, so resume continues from the same data")


@dataclass
class CollectorKeys:
    backend: str = key("local", CHOICE("local", "ray", "preallocated"),
                       "local: TorchRL's collector, workers are processes on this machine; ray: Ray actors, here or on "
                       "a cluster (ray.*); preallocated: one of deeprl's torch envs stepped into buffers allocated once, "
                       "in the training process (docs/scaling.md)")
    workers: int = key(1, INT(1), "collection workers (TorchRL's multi-process or Ray collector), each stepping "
                                  "env.num_envs / workers copies; 1 with backend=local: collection in the training process")
    sync: bool = key(True, BOOL, "workers > 1: true waits for every worker's share of a batch; false takes each "
                                 "worker's batch as it comes (off-policy algorithms), weights pushed after each update")


@dataclass
class RayKeys:
    address: str | None = key(None, Rule("str_or_null"), "null: a Ray instance on this machine for the run; auto: the "
                                                          "cluster started here (ray start --head); <host>:<port>: its head")
    num_cpus: float = key(1.0, FLOAT(0.0, low_open=True), "CPUs each collection worker reserves (its torch threads too)")
    num_gpus: float = key(0.0, FLOAT(0.0), "GPUs each collection worker reserves (the learner stays in this process)")
    connect_timeout: float = key(10.0, FLOAT(0.0, low_open=True), "seconds to reach ray.address before the run stops")


@dataclass
class RunKeys:
    # below 2**31: NumPy takes seeds below 2**32, and each env copy and evaluation episode adds to it
    seed: int = key(0, INT(0, 2**31 - 1), "drives torch, numpy, random, the envs and their action spaces")
    device: str = key("cpu", CHOICE("cpu", "cuda", "auto"), "cpu | cuda | auto (cuda when available)")
    threads: int | str = key("auto", Rule("int_or_auto", 1),
                             "torch's intra-op threads: auto (1 per run; docs/training.md \"Threads\") or a number")
    total_frames: int = key(50_000, INT(1), "environment steps, summed over parallel envs")
    resume: str | None = key(None, Rule("str_or_null"), "a run directory: continue its last checkpoint in the same directory")
    progress: str = key("auto", CHOICE("auto", "bar", "lines", "off"), "auto (bar on a terminal, lines otherwise) | bar | lines | off")
    compile: bool = key(False, BOOL, "torch.compile the update and the collector's policy (off: on a CPU it costs more "
                                     "than it saves; docs/training.md \"Threads\" and benchmarks/results/compile-2026-12-14.md)")
    cudagraphs: bool = key(False, BOOL, "wrap the collector's policy in CUDA graphs (device=cuda only)")
    eval: EvalKeys = field(default_factory=EvalKeys)
    checkpoint: CheckpointKeys = field(default_factory=CheckpointKeys)
    collector: CollectorKeys = field(default_factory=CollectorKeys)
    ray: RayKeys = field(default_factory=RayKeys)
