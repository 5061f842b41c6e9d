# SAC hyperparameters keyed by env id; each id's entries override `default:`.
default:
  n_envs: 8
  n_timesteps: 150000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs: {net_arch: [128, 128]}
  eval_freq: 50000
  checkpoint_freq: 50000
rwvtol/Hexacopter-Hover-v1:
  # td3.yml's recipe with SAC's learning rate (16 batched vehicles, 4 gradient steps per batched step, 3-step
  # returns, the precise hover reward, curriculum, best snapshot). Measured on seed 0 (20 evaluation
  # episodes, seeds 10000..): with 1-step returns 0 % success and 1.46 m median final error at 200k steps; with
  # 3-step returns 80 % success, 8.0 cm / 0.014 rad, no crash, at 300k.
  n_envs: 16
  n_timesteps: 300000
  gradient_steps: 4
  n_steps: 3
  curriculum: {start: 0.1, until: 0.5}
  env_kwargs: {reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}}
  select_best: {episodes: 16}
  checkpoint_freq: 100000
