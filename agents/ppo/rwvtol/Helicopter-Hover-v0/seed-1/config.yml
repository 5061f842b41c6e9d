algo: ppo
env_id: rwvtol/Helicopter-Hover-v0
env_kwargs:
  reward_weights:
    precision: 0.5
    precision_scale: 10.0
    attitude: 1.0
seed: 1
n_envs: 32
timesteps: 5000000
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
action_noise: null
policy: MlpPolicy
frame_stack: 1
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
    - 64
    - 64
    log_std_init: -1.5
    activation_fn: tanh
curriculum: null
select_best:
  episodes: 16
  eval_freq: 100000
