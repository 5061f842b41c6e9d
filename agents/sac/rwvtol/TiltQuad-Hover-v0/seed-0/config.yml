algo: sac
env_id: rwvtol/TiltQuad-Hover-v0
env_kwargs: {}
seed: 0
n_envs: 8
timesteps: 150000
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
action_noise: null
policy: MlpPolicy
hyperparams:
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  policy_kwargs:
    net_arch:
    - 128
    - 128
