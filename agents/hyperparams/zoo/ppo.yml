# rl-baselines3-zoo format (its strings are evaluated by the zoo itself), mirroring ../ppo.yml.
# python -m rl_zoo3.train --algo ppo --env rwvtol/Hexacopter-Hover-v1 --gym-packages rwvtol_gym \
#     --conf-file agents/hyperparams/zoo/ppo.yml
rwvtol/Hexacopter-Hover-v1: &rwvtol-ppo
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0}"
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5)"
rwvtol/Hexacopter-Track-v1: *rwvtol-ppo
rwvtol/Helicopter-Hover-v0: *rwvtol-ppo
rwvtol/Helicopter-Track-v0: *rwvtol-ppo
rwvtol/TiltQuad-Hover-v0: *rwvtol-ppo
rwvtol/TiltQuad-Track-v0: *rwvtol-ppo
