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
rwvtol/Hexacopter-Hover-v1: &dr_precise_hover
  # Memory and the precise Hover recipe of ppo.yml: the policy sees its last 8 observations (80 ms of rotor
  # speeds, velocities and rates: how this airframe answers its commands, from which the mass and thrust it
  # flies can be inferred), the best snapshot is chosen on held-out randomised episodes. The memoryless
  # default recipe above held a steady 10 cm offset (0 % success, nominal and under mismatch).
  n_timesteps: 3000000
  learning_rate: linear_0.0003
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: {net_arch: [64, 64], log_std_init: -3.0, activation_fn: tanh}
  curriculum: {start: 0.1, until: 0.25}
  frame_stack: 8
  select_best: {episodes: 16}
  eval_freq: 100000
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    disturbances: &mismatch
      mass_range: 0.2
      inertia_range: 0.2
      thrust_coefficient_range: 0.2
      drag_coefficient_range: 0.2
      arm_length_range: 0.2
# The other five envs (issue 14): each env's recipe of ppo.yml, with the same memory (8 stacked observations),
# the same randomisation and the best snapshot on held-out randomised episodes.
rwvtol/TiltQuad-Hover-v0:
  # The shipped agent (one seed, this entry) hovers in 10 % of the benchmark's episodes. ppo.yml's newer
  # TiltQuad-Hover recipe on these ranges (the position-error integral in the observation, 4.5M steps with the
  # precision phase; seed 0, 2026-12-20) did not learn either: held-out error 0.6-1.7 m from 2.7M steps on, and
  # on the 20 evaluation episodes 0 % success, 0.49 m, 20 % crashes.
  <<: *dr_precise_hover
  n_timesteps: 4000000
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0, activation_fn: tanh}
  checkpoint_freq: 500000
rwvtol/Helicopter-Hover-v0:
  # ppo.yml's helicopter recipe when these were trained: the defaults (the precise one degraded two of three seeds
  # there; ppo.yml now adds the precision kernel and attitude weight 1.0, not tried with randomisation)
  n_timesteps: 3000000
  frame_stack: 8
  select_best: {episodes: 16}
  eval_freq: 100000
  env_kwargs: {disturbances: *mismatch}
rwvtol/Hexacopter-Track-v1: &dr_track
  n_timesteps: 5000000
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.5, activation_fn: tanh}
  frame_stack: 8
  select_best: {episodes: 16}
  eval_freq: 250000
  env_kwargs: {disturbances: *mismatch}
rwvtol/TiltQuad-Track-v0: *dr_track
rwvtol/Helicopter-Track-v0: *dr_track
