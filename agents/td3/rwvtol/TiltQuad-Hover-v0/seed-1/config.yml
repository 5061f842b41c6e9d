algo: td3
env_id: rwvtol/TiltQuad-Hover-v0
env_kwargs:
  reward_weights:
    precision: 0.5
    precision_scale: 10.0
    attitude: 1.0
  position_error_limit: 0.25
  action_interface: wrench
  observation_frame: setpoint
  attitude_error_limit: 0.1
seed: 1
n_envs: 16
timesteps: 500000
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
action_noise:
  type: normal
  sigma: 0.1
policy: MlpPolicy
frame_stack: 1
train_episode_steps: 500
hyperparams:
  learning_rate: 0.001
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  n_steps: 3
  policy_kwargs:
    net_arch:
    - 128
    - 128
    actor_hidden:
    - position_error
  action_smoothness:
    temporal: 1.0
    spatial: 1.0
    sigma: 0.05
curriculum:
  start: 0.1
  until: 0.5
  final: 1.0
  final_from: 0.8
  final_learning_rate: 0.0001
select_best:
  episodes: 32
  eval_freq: 25000
