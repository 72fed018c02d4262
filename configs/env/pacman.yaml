# A small Pac-Man (Module 4's and INFOB2KI's feature example; deeprl/envs/pacman.py): a 5x3 maze, 3 food,
# one ghost moving at random. -1 a step, +10 a food, +500 for the last, -500 when caught (Berkeley's rewards).
# Transition rewards R(s, a, s'); 794 states, so value iteration gives the optimum to score against.
name: pacman
num_envs: 64
max_episode_steps: 100
solved_return: null
food_reward: 10.0
win_reward: 500.0
lose_reward: -500.0
step_reward: -1.0
