# TD3 with domain randomisation (issue 14): td3.yml's off-policy recipe, trained on episodes whose physical
# parameters are randomised (±20 % on mass, principal inertias, thrust and drag coefficients and arm length, the
# "mismatch" condition of rwvtol_gym.disturbances); the best snapshot is chosen on held-out randomised episodes.
# The policy is not told the parameters and keeps td3.yml's memoryless observation. Why: trained on the nominal
# airframe only, the 600k-step TD3 agents already fly 95-97 % of `mismatch` episodes within 5 % of the rivals'
# RMS error, the closest of any agent to the moonshot of the robustness benchmark.
# Tried on the Track envs and not kept (seed 0, these settings, 600k steps, 23 minutes each with two runs sharing the
# machine; 20 randomised evaluation episodes after training): Hexacopter-Track 0 % success, RMS position error
# 0.325 m, final 29 cm (the rival: 0.179 m under mismatch); TiltQuad-Track 0 %, RMS 0.48 m, final attitude error
# 0.35 rad, 10 % of episodes ended early. The Track envs keep PPO-DR.
# Run: python train.py --algo td3 --env rwvtol/Hexacopter-Hover-v1 --hyperparams agents/hyperparams/td3-dr.yml \
#        --out agents/td3-dr/rwvtol/Hexacopter-Hover-v1/seed-0 --no-progress-bar
default:
  n_envs: 16
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  n_steps: 3
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs: {net_arch: [128, 128]}
  curriculum: {start: 0.1, until: 0.25}
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    disturbances:
      mass_range: 0.2
      inertia_range: 0.2
      thrust_coefficient_range: 0.2
      drag_coefficient_range: 0.2
      arm_length_range: 0.2
  select_best: {episodes: 16}
  eval_freq: 50000
  checkpoint_freq: 100000
rwvtol/Helicopter-Hover-v0:
  # td3.yml's helicopter setting: the tail rotor makes it learn more slowly (8 gradient steps per batched step)
  gradient_steps: 8
