# @package _global_
# Q-learning to the decks' converged 4x3 gridworld: living reward 0, noise 0.2, gamma 0.9 (CSE 478 Robot
# Autonomy's value-iteration slide, INFOB2KI's Q-values), where V* is .64 .74 .85 / .57 .57 / .49 .43 .48 .28.
#   python -m deeprl.train algo=qlearning env=gridworld +deck=qlearning-gridworld
# Why the default (configs/tuned/qlearning-gridworld.yaml) ends short of it there, with 78% of the states
# optimal: from the start at (1,1), with GLIE's epsilon (c/k, about 0.01 after a hundred episodes a copy),
# the bottom row's off-route states are rarely visited, and there the best actions lead by a hundredth
# (Q*(2,1): left .431, right .420; Q*(4,1): left .277, down .267), about the noise of a few hundred
# visits' estimates. The decks' own settings (alpha 0.1 constant, epsilon 1 -> 0.05) never make the step
# small enough (INFOB2KI: "you have to eventually make the learning rate small enough").
# Here: exploring starts (every episode starts in a cell drawn at random), a constant epsilon of 0.5
# (Q-learning is off-policy: its estimates do not depend on how it explores), alpha = 1 / N(s,a)^0.85
# (closer to the sample average than the default 0.7: less noise late, yet the first wrong targets are
# forgotten), and 2M frames (about half a minute). Chosen on seeds 0-2; on seeds 3-7 every run is optimal
# in all nine states, with every utility within 0.01 of the deck's (benchmarks/results/deck-gridworld-2026-12-22.md).
total_frames: 2000000
env:
  living_reward: 0.0
  start: any
algo:
  epsilon_schedule: constant
  eps_start: 0.5
  alpha_schedule: visits
  alpha_power: 0.85
