# A small grid for the wall-clock of concurrent runs (README, "Grids of runs"): PPO with the shipped
# settings of agents/hyperparams/ppo.yml on two Hover envs × two seeds, 100k steps each.
#   python -m rwvtol_gym.experiments benchmarks/grid_4runs.yml --out /tmp/grid-w1 --workers 1
#   python -m rwvtol_gym.experiments benchmarks/grid_4runs.yml --out /tmp/grid-w2 --workers 2
out: ../runs/grid_4runs
seeds: [0, 1]
timesteps: 100000
eval_episodes: 5
algorithms:
  ppo: {algo: ppo, hyperparams: ../agents/hyperparams/ppo.yml}
grid:
  - envs: [rwvtol/Hexacopter-Hover-v1, rwvtol/TiltQuad-Hover-v0]
    algorithms: [ppo]
