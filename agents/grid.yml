# The shipped agents: one grid of training runs, run by `python -m rwvtol_gym.experiments agents/grid.yml`
# (Ray when installed, `pip install -e .[ray]`; else one run after another). Runs go to
# agents/<algorithm>/<env id>/seed-<k>/; finished ones are skipped, interrupted ones resume. Add `--prune` to
# drop the resume checkpoints and tensorboard logs of finished runs (they are not shipped), `--only GLOB` to
# retrain a subset (e.g. --only 'sac/*'). Budgets and settings per env are in the hyperparameter files.
out: .
seeds: [0]          # one seed per agent unless a block says more
eval_episodes: 20   # harness episodes after training (seeds 10000..10019)
algorithms:
  ppo: {algo: ppo, hyperparams: hyperparams/ppo.yml}
  sac: {algo: sac, hyperparams: hyperparams/sac.yml}
  td3: {algo: td3, hyperparams: hyperparams/td3.yml}
  # PPO on episodes with randomised physical parameters (the "mismatch" ranges; see its file)
  ppo-dr: {algo: ppo, hyperparams: hyperparams/ppo-dr.yml}
  # TD3 on the same randomised episodes (see its file)
  td3-dr: {algo: td3, hyperparams: hyperparams/td3-dr.yml}
grid:
  # Every PPO recipe on five training seeds (the benchmark reports IQM and 95 % intervals over them)
  - algorithms: [ppo]
    seeds: [0, 1, 2, 3, 4]
    envs:
      - rwvtol/Hexacopter-Hover-v1
      - rwvtol/Helicopter-Hover-v0
      - rwvtol/Hexacopter-Track-v1
      - rwvtol/TiltQuad-Track-v0
      - rwvtol/Helicopter-Track-v0
      - rwvtol/TiltQuad-Hover-v0
  - algorithms: [sac]
    envs: [rwvtol/TiltQuad-Hover-v0, rwvtol/Hexacopter-Hover-v1]
  # The off-policy recipe (n-step returns, CAPS; TiltQuad through its body-wrench actions) on five training seeds
  - algorithms: [td3]
    seeds: [0, 1, 2, 3, 4]
    envs: [rwvtol/Hexacopter-Hover-v1, rwvtol/Helicopter-Hover-v0, rwvtol/TiltQuad-Hover-v0]
  # The randomised agents (issue 14): five training seeds on four envs, one on the others
  - algorithms: [ppo-dr]
    envs: [rwvtol/TiltQuad-Hover-v0, rwvtol/Hexacopter-Track-v1]
  - algorithms: [ppo-dr]
    seeds: [0, 1, 2, 3, 4]
    envs:
      - rwvtol/Helicopter-Hover-v0
      - rwvtol/TiltQuad-Track-v0
      - rwvtol/Hexacopter-Hover-v1
      - rwvtol/Helicopter-Track-v0
  # The off-policy recipe on randomised airframes, five training seeds on the two Hover envs it learns
  - algorithms: [td3-dr]
    seeds: [0, 1, 2, 3, 4]
    envs: [rwvtol/Hexacopter-Hover-v1, rwvtol/Helicopter-Hover-v0]
