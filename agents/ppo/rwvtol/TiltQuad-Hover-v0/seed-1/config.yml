algo: ppo
env_id: rwvtol/TiltQuad-Hover-v0
env_kwargs:
  integral_observation: true
  reward_weights:
    attitude: 1.0
    precision: 0.5
    precision_scale: 10.0
seed: 1
n_envs: 32
timesteps: 4000000
normalize:
  clip_obs: 10.0
  norm_obs: true
  norm_reward: true
action_noise: null
policy: MlpPolicy
frame_stack: 1
hyperparams:
  batch_size: 1024
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.995
  learning_rate: linear_0.0003
  n_epochs: 10
  n_steps: 128
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -3.0
    net_arch:
    - 128
    - 128
  sde_sample_freq: 8
  use_sde: true
curriculum:
  start: 0.1
  until: 0.25
select_best:
  episodes: 16
  eval_freq: 100000
