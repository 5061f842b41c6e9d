# Generated from ../ppo.yml by `python -m rwvtol_gym.zoo write-hyperparams`: edit that file, not this.
# rl-baselines3-zoo format (its strings are evaluated by the zoo itself); eval/checkpoint frequencies are
# the zoo's --eval-freq/--save-freq flags.
# python -m rwvtol_gym.zoo train --algo ppo --env rwvtol/Hexacopter-Hover-v1 \
#     --conf-file agents/hyperparams/zoo/ppo.yml
rwvtol/Helicopter-Hover-v0:
  n_envs: 32
  n_timesteps: 5000000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.5, activation_fn=nn.Tanh)
  env_kwargs: {reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Helicopter-Track-v0:
  n_envs: 32
  n_timesteps: 5000000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-1.5, activation_fn=nn.Tanh)
  env_kwargs: {integral_observation: true}
rwvtol/Hexacopter-Hover-v1:
  n_envs: 32
  n_timesteps: 3500000
  policy: rwvtol_gym.actor_critic.PrivilegedCriticPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-3.0, activation_fn=nn.Tanh, actor_hidden=[0, 1, 2])
  use_sde: true
  sde_sample_freq: 8
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {final: 0.1, final_from: 0.86, final_learning_rate: 0.0001, start: 0.1, until: 0.25}}]
  env_kwargs: {position_error_limit: 0.5, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/Hexacopter-Track-v1:
  n_envs: 32
  n_timesteps: 5000000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-3.0, activation_fn=nn.Tanh)
  use_sde: true
  sde_sample_freq: 8
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.25}}]
  env_kwargs: {integral_observation: true, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
rwvtol/TiltQuad-Hover-v0:
  n_envs: 32
  n_timesteps: 4500000
  policy: rwvtol_gym.actor_critic.PrivilegedCriticPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-3.0, activation_fn=nn.Tanh, actor_hidden=[0, 1, 2])
  use_sde: true
  sde_sample_freq: 8
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {final: 0.1, final_from: 0.89, final_learning_rate: 0.0001, start: 0.1, until: 0.25}}]
  env_kwargs: {integral_observation: true, position_error_limit: 0.25, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0, rates: 0.1, tilt: 0.2}}
rwvtol/TiltQuad-Track-v0:
  n_envs: 32
  n_timesteps: 5000000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True, clip_obs=10.0)
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-3.0, activation_fn=nn.Tanh)
  use_sde: true
  sde_sample_freq: 8
  callback: [{rwvtol_gym.zoo.InitialStateCurriculum: {start: 0.1, until: 0.25}}]
  env_kwargs: {integral_observation: true, reward_weights: {attitude: 1.0, precision: 0.5, precision_scale: 10.0}}
