# Generated from ../sac.yml by `python -m rwvtol_gym.zoo write-hyperparams`: edit that file, not this.
# rl-baselines3-zoo format (its strings are evaluated by the zoo itself); eval/checkpoint frequencies are
# the zoo's --eval-freq/--save-freq flags.
# python -m rwvtol_gym.zoo train --algo sac --env rwvtol/Hexacopter-Hover-v1 \
#     --conf-file agents/hyperparams/zoo/sac.yml
rwvtol/Helicopter-Hover-v0:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: dict(net_arch=[128, 128])
rwvtol/Helicopter-Track-v0:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: dict(net_arch=[128, 128])
rwvtol/Hexacopter-Hover-v1:
  n_envs: 16
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  policy_kwargs: dict(net_arch=[128, 128])
  n_steps: 3
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.5}}]
  env_kwargs: {reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Hexacopter-Track-v1:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: dict(net_arch=[128, 128])
rwvtol/TiltQuad-Hover-v0:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: dict(net_arch=[128, 128])
rwvtol/TiltQuad-Track-v0:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: dict(net_arch=[128, 128])
