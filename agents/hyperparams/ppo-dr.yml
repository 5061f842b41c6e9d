# PPO with domain randomisation (issue 6): the default PPO settings of ppo.yml, trained on episodes whose
# physical parameters are randomised (±20 % on mass, principal inertias, thrust and drag coefficients and arm
# length, the "mismatch" condition of rwvtol_gym.disturbances). The policy is not told the parameters.
# Run: python train.py --algo ppo --env rwvtol/Hexacopter-Hover-v1 --hyperparams agents/hyperparams/ppo-dr.yml \
#        --out agents/ppo-dr/rwvtol/Hexacopter-Hover-v1/seed-0 --no-progress-bar
default:
  n_envs: 32
  n_timesteps: 1000000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.5, activation_fn: tanh}
  eval_freq: 200000
  checkpoint_freq: 250000
rwvtol/Hexacopter-Hover-v1:
  env_kwargs:
    disturbances:
      mass_range: 0.2
      inertia_range: 0.2
      thrust_coefficient_range: 0.2
      drag_coefficient_range: 0.2
      arm_length_range: 0.2
