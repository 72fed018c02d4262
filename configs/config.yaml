# deeprl: one run = algo x env x network, plus what every run shares.
# Groups mirror modules: algo/dqn.yaml <-> deeprl/algos/dqn.py, env/cartpole.yaml <-> deeprl/envs.
# tuned/<algo>-<env>.yaml holds hyperparameters tuned for that pair; it is applied automatically,
# and anything can still be overridden from the command line (key=value).
defaults:
  - _self_
  - algo: dqn
  - env: cartpole
  - network: mlp
  - logger: tensorboard
  - optional tuned: ${algo}-${env}
  - override hydra/job_logging: none  # deeprl writes the run's train.log itself (deeprl/run.py)

seed: 0                 # drives torch, numpy, random, the envs and their action spaces
device: cpu             # cpu | cuda | auto (cuda when available)
threads: auto           # torch's intra-op threads: auto (1 per run; README "Threads") or a number
total_frames: 50000     # environment steps, summed over parallel envs
resume: null            # a run directory: continue its last checkpoint in the same directory
progress: auto          # auto (bar on a terminal, lines otherwise) | bar | lines | off
compile: false          # torch.compile the collector's policy (pays on GPU; not on 2 CPU cores)
cudagraphs: false       # wrap the collector's policy in CUDA graphs (device=cuda only)

eval:
  episodes: 20          # greedy episodes on a separate env instance
  interval_frames: 10000
  seed_offset: 1000000  # eval env seed = seed + seed_offset, away from the training env's seeds
  stop_on_solve: false  # stop training once a periodic evaluation reaches env.solved_return
  video: true           # eval/video (and videos/*.gif): one evaluation episode, for pixel envs and CartPole
  video_every: 5        # ... at the end of a run and every this many evaluations (0: only at the end)

checkpoint:
  interval_frames: 10000
  keep_last: 2
  replay_buffer: true   # save the replay buffer too, so resume continues from the same data

hydra:
  run:
    dir: runs/${hydra:runtime.choices.algo}-${hydra:runtime.choices.env}/${now:%Y-%m-%d}_${now:%H-%M-%S}-s${seed}
  job:
    chdir: false
  output_subdir: null   # no .hydra/: deeprl writes the resolved config.yaml and train.log itself, and a refused
                        # command (a bad network, a directory in use) must leave nothing in the run directory
