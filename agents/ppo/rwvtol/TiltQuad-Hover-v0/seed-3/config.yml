algo: ppo
env_id: rwvtol/TiltQuad-Hover-v0
env_kwargs:
  reward_weights:
    precision: 0.5
    precision_scale: 10.0
    attitude: 1.0
    tilt: 0.2
    rates: 0.1
  integral_observation: true
  position_error_limit: 0.25
seed: 3
n_envs: 32
timesteps: 4500000
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
action_noise: null
policy: MlpPolicy
frame_stack: 1
train_episode_steps: null
hyperparams:
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: linear_0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -3.0
    activation_fn: tanh
    actor_hidden:
    - position_error
  use_sde: true
  sde_sample_freq: 8
curriculum:
  start: 0.1
  until: 0.25
  final: 0.1
  final_from: 0.89
  final_learning_rate: 0.0001
select_best:
  episodes: 16
  eval_freq: 100000
