# Deep Q-network (Mnih et al. 2015): experience replay + target network.  deeprl/algos/dqn.py
name: dqn
lr: 0.001               # Adam step size
lr_end: null            # decay lr linearly to this over total_frames (null: constant)
gamma: 0.99             # discount
n_steps: 1              # TD target over n rewards, then bootstrap (Rainbow's multi-step returns)
batch_size: 128         # transitions per gradient step
buffer_size: 100000     # replay buffer capacity (transitions)
warmup_frames: 1000     # uniform-random actions before learning starts
frames_per_batch: 64    # frames collected between rounds of gradient steps
updates_per_batch: 16   # gradient steps per collected batch
eps_start: 1.0          # epsilon-greedy: initial exploration rate
eps_end: 0.05
eps_anneal_frames: 10000
loss: smooth_l1         # smooth_l1 (Huber) | l2
double_dqn: true        # choose a' with the online net, value it with the target net
target_update: soft     # soft (Polyak, tau per step) | hard (copy every target_update_interval steps)
tau: 0.005
target_update_interval: 500
max_grad_norm: 10.0
