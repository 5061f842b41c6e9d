# Generated from ../td3.yml by `python -m rwvtol_gym.zoo write-hyperparams`: edit that file, not this.
# rl-baselines3-zoo format (its strings are evaluated by the zoo itself); eval/checkpoint frequencies are
# the zoo's --eval-freq/--save-freq flags.
# python -m rwvtol_gym.zoo train --algo td3 --env rwvtol/Hexacopter-Hover-v1 \
#     --conf-file agents/hyperparams/zoo/td3.yml
rwvtol/Helicopter-Hover-v0:
  n_envs: 16
  n_timesteps: 450000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {final: 1.0, final_from: 0.5333333333333333, final_learning_rate: 0.0001, start: 0.1, until: 0.3333333333333333}}]
  env_kwargs: {max_episode_steps: 500, position_error_limit: 0.5, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Helicopter-Track-v0:
  n_envs: 16
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.5}}]
  env_kwargs: {reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Hexacopter-Hover-v1:
  n_envs: 16
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {final: 0.1, final_from: 0.8, final_learning_rate: 0.0001, start: 0.1, until: 0.5}}]
  env_kwargs: {max_episode_steps: 500, position_error_limit: 0.25, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Hexacopter-Track-v1:
  n_envs: 16
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.5}}]
  env_kwargs: {reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/TiltQuad-Hover-v0:
  n_envs: 16
  n_timesteps: 500000
  policy: rwvtol_gym.actor_critic.PrivilegedCriticTD3Policy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128], actor_hidden=[0, 1, 2])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {final: 1.0, final_from: 0.8, final_learning_rate: 0.0001, start: 0.1, until: 0.5}}]
  env_kwargs: {action_interface: wrench, attitude_error_limit: 0.1, max_episode_steps: 500, observation_frame: setpoint, position_error_limit: 0.25, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/TiltQuad-Track-v0:
  n_envs: 16
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False, clip_obs=10.0)
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  n_steps: 3
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.5}}]
  env_kwargs: {reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
