algo: td3
env_id: rwvtol/Hexacopter-Hover-v1
env_kwargs:
  position_error_limit: 0.25
  reward_weights:
    attitude: 1.0
    precision: 0.5
    precision_scale: 10.0
seed: 2
n_envs: 16
timesteps: 300000
normalize:
  clip_obs: 10.0
  norm_obs: true
  norm_reward: false
action_noise:
  sigma: 0.1
  type: normal
policy: MlpPolicy
frame_stack: 1
train_episode_steps: 500
hyperparams:
  action_smoothness:
    sigma: 0.05
    spatial: 1.0
    temporal: 1.0
  batch_size: 256
  buffer_size: 300000
  gamma: 0.99
  gradient_steps: 8
  learning_rate: 0.001
  learning_starts: 5000
  n_steps: 3
  policy_kwargs:
    net_arch:
    - 128
    - 128
  tau: 0.005
  train_freq: 1
curriculum:
  start: 0.1
  until: 0.5
  final: 0.1
  final_from: 0.8
  final_learning_rate: 0.0001
select_best:
  episodes: 32
  eval_freq: 25000
