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
