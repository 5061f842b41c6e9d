# TD3 hyperparameters keyed by env id; each id's entries override `default:`.
# The off-policy recipe of issue 13: 300k env steps on 16 batched vehicles, 4 gradient steps per batched step
# (update-to-data ratio 0.25, so the gradient update, ~2.5 ms each on this CPU, stays within a few minutes), with
# 3-step returns in the critic's target. Measured on Hexacopter-Hover-v1, seed 0, 300k steps, 20 evaluation
# episodes (seeds 10000..), one change at a time:
# - 1-step returns (SB3's default): every episode survives but hovers 14.5 cm off (0 % success);
#   at UTD 1 (4 envs) 31.7 cm after 1,060 s; batch 1024 and a 64x64 net: every episode crashes;
# - 3-step returns (n_steps: 3, SB3's NStepReplayBuffer): 100 % success at 200k steps, 2.3 cm / 0.003 rad at
#   300k, in about 390 s of training. Value information travels three steps per backup instead of one,
#   which is what a low update-to-data ratio lacks.
# Over five training seeds (the README's benchmark) it hovers on every one; at 300k steps it was seed-fragile on the
# helicopter and imprecise on the hexacopter, which now add CAPS's smooth-action terms and more changes (below); on
# the vehicle's own actions it does not learn TiltQuad-Hover in 300k steps (0 %, 1.1-1.8 m at 4 or 8 gradient
# steps); through the env's body-wrench actions it does (90-95 % a seed, rwvtol/TiltQuad-Hover-v0 at the end).
# On TiltQuad-Hover the tilt-rate actions integrate into the tilt angles, so a biased actor output drifts the
# tilts; a prototype that made the tilt actions angle commands through a servo (tilt rate (α_cmd − α)/0.05 s,
# clipped) did not help: 0 % success, 1.1 m / 0.27 rad after 300k steps (not kept). Nor did the position-error
# integral in the observation (integral_observation, which took PPO there from 30-95 % to 85-100 % per seed):
# seeds 0 and 1, 300k steps, 0 % success, 2.7 / 2.4 m and 1.3 / 1.6 rad (20 evaluation episodes each), worse than
# without it; about 9 minutes a run with two sharing the machine (not kept). Nor did PPO's tilt cost (reward weight
# tilt 0.2, which took PPO's crashes from 12 % to 5 %; seed 0, 2026-12-21): 0 % success, 0.97 m / 0.24 rad on the
# 20 evaluation episodes (held-out 1.4 m at 300k steps), about 10 minutes beside a PPO run (not kept).
# SB3-contrib's CrossQ (batch-normalised critics, no target network) with these settings (16 envs, 4 gradient
# steps, 3-step returns, curriculum until 0.5, the precise reward; pi and qf 256-256, no action noise: it
# explores with its entropy term) on seed 0: held-out error 2.5 m at 50k steps, 0.78 m at 150k, 0.44 m at 300k;
# 0 % success, 0.33 m / 0.17 rad on the 20 evaluation episodes. Closer than TD3, but not a hover, and at 32 ms
# per gradient step (TD3's 128-128 update: 6 ms, SAC's at 256-256: 25 ms, all idle with one torch thread) the
# run took 3,850 s beside other work (not kept).
# Session 21 (2026-12-21), TiltQuad-Hover, these defaults with one change each, seed 0, 300k steps, 20 evaluation
# episodes (seeds 10000..), all 0 % success: action noise 0.03 with target-policy noise 0.05 (clip 0.1), 1.19 m /
# 0.48 rad, 20 % crashes; the same with PPO's tilt and rate weights (tilt 0.2, rates 0.1), 0.79 m / 0.30 rad, 30 %;
# effort weight 0.2 (from 0.02), 1.15 m, 20 %; effort 0.5 with smoothness 0.1, 1.03 m, 25 %; the actor's output
# layer initialised 100 times smaller (SB3's PPO init, so the first policy flies about the trim), 1.00 m, 15 %,
# and with it learning_starts 256 (no uniform-random warm-up), 1.23 m, 30 %. Each run about 8 minutes, two sharing.
# What they share: the training episodes end after 15-60 steps for the first 20k steps, shorter than the trim action
# flown open loop (a median of 478 steps at the curriculum's start, scale 0.1; 185 at full scale; 64 episodes), and
# reach 600-850 steps only at 170-240k, so most of the budget goes to staying up. The first run's policy at 300k holds
# its propellers tilted against each other (e.g. -0.65 / +0.60 / +0.53 / -0.51 rad) and its rotor actions change by
# 0.46-1.33 a step on average.
# Session 22: CAPS's smooth-action terms (action_smoothness as on Helicopter-Hover, below) on these defaults, held-out
# snapshots every 25k steps on 32 episodes, seed 0: 0 % success, 0.85 m / 0.24 rad, 15 % crashes; the actions stop
# chattering (action change 5.6e-4 a step) but the tilted hover is not learned. With the helicopter's other changes
# too (saturated error, 5 s episodes, 8 gradient steps) it stayed up 387 of 1,000 held-out steps at 150k; stopped.
# Session 24: the CAPS run for 1M steps (buffer_size 1000000, curriculum until 0.5 of it), seed 0, 2,111 s: held-out
# episodes last 911-1,000 steps from 700k, but the held-out error stays 0.59-1.42 m from 550k to 1M; the selected
# snapshot (850k) flies 0 % success, 0.63 m / 0.28 rad, no crash, its tilts at or near the 60 deg stops in 7 of 16
# episodes. Not the budget; not kept.
# Session 25: the whole Hexacopter-Hover recipe (below) on TiltQuad-Hover, seed 0, 300k steps, 1,111 s: 0 % success,
# 85 % crashes on the 20 evaluation episodes (held-out episodes 687 steps long at 300k); with reward weight tilt 0.2
# too, 1,065 s: 0 %, 100 % crashes. Not kept.
# Session 26: the session-22 CAPS run (these defaults, action_smoothness, snapshots every 25k on 32 episodes), seed 0,
# 300k steps, ~530 s a run two sharing, with one change each, on its 20 evaluation episodes (median final error):
# - the setpoint's tilt trim observed (α − α*, α* the trim nearest level hover, tiltquad.tilted_hover_inputs) and a
#   cost 0.2 on mean(((α − α*)/α_max)²) (prototype options, removed): 0 %, 1.02 m / 0.42 rad, 25 % crashes; with the
#   cost 1.0: 0 %, 1.45 m / 0.22 rad, 15 %. The first holds a steady hover 0.37-1.18 m and 0.13-0.64 rad off (spread
#   over the last 2 s <= 4 cm), its farthest tilt 0.24-0.62 rad from the trim, on level setpoints too (1.04 m /
#   0.65 rad);
# - the position and velocity errors in body axes as well (prototype option, removed): 0 %, 1.12 m / 0.34 rad;
# - 256-256 networks: held-out 1.59 m at 250k (stopped); with the trim and body-axes blocks: 1.17 m (stopped);
# - the setpoint attitude's range widened with the curriculum (session script): held-out 2.1 m at 225k (stopped).
# What the random setpoint attitude costs, the task patched by a session script (training and evaluation alike):
# level setpoints 0.107 m / 0.12 rad, 5 % crashes (0 % success, the attitude above 0.1 rad); yaw-only setpoints
# (±0.5 rad) 0.56 m / 0.20 rad, 20 %; level with the tilt actions zeroed (a plain quadrotor) 0.148 m / 0.058 rad.
# So the tilting rotors are not what TD3 lacks at level; the random setpoint attitude is. In the setpoint's heading
# frame (a session script turning the world-frame errors and the rotations by -ψ_d): yaw-only setpoints 0.146 m /
# 0.145 rad (its last snapshot; held-out 0.33-1.44 m before), roll and pitch only 0.93 m / 0.30 rad, the task's
# setpoints 0.56 m / 0.35 rad (with the trim observation and cost: 0.82 m). The yaw is a matter of frame; the
# tilted hover (roll and pitch held by tilted propellers) is what 300k steps do not teach. 0 % success in every run.
# The tilt-rate actions scaled by 0.2 (±1.2 rad/s): 0.75 m / 0.41 rad, 35 % crashes; in the heading frame, 0.80 m.
# In the heading frame, action noise 0.2: 0.58 m / 0.27 rad, 10 % crashes; gamma 0.995: 1.00 m / 0.42 rad, 45 %.
# Session 27, the same base: the actor on the error saturated at 0.25 m alone (PPO's TiltQuad-Hover observation;
# position_error_limit 0.25, actor_hidden [position_error], PrivilegedCriticTD3Policy): held-out 2.1-3.7 m at
# 50k-250k steps (the base ends 0.85 m off on its evaluation episodes), stopped. The last 4 observations stacked
# (frame_stack: 4) cannot train off-policy with normalisation (train.py now refuses it; it crashed at the first
# stored transition).
# Session 28, the same base with the tilt actions as angle commands about the setpoint's trim through a 0.05 s servo
# (a session-script prototype: alpha_cmd = alpha*(R_d) + a * alpha_max, tilt rate clip((alpha_cmd - alpha) / 0.05 s)):
# 0 % success, 0.65 m / 0.39 rad, 15 % crashes; steady hovers in the wrong pose, tilts 0.43-0.88 rad from the trim in
# opposed pairs against alternating rotor speeds, yaw error 0.13-0.51 rad (docs/learning.md). Not kept.
# Session 29, the same base with the actions as a desired body wrench through the static allocation (a session-script
# prototype, Ryll et al.'s: force m g (e3 + (0.5, 0.5, 1) a[0:3]), torque 1 N m a[3:6], the minimum-norm thrust
# components M^+ W give each propeller's thrust and tilt, the tilts through the 0.05 s servo; a PD law through it
# holds the tilted hover within 4e-7 m in 8 of 8 episodes): 0 % success, 0.66 m / 0.20 rad, 5 % crashes, steady hovers
# 0.3-0.75 m below the setpoint; with the errors observed in body axes instead, 0.66 m / 0.43 rad, 15 %; with the
# hexacopter's whole recipe (below) instead of this base, 0.51 m / 0.32 rad, 20 %. The null space of the allocation
# and the integrating tilts are not what stops TD3. Its critic's value peaks within 0.2 m of the setpoint and asks for
# more vertical force at the steady hover; the actor does not follow. CAPS weights 0.1: 0.76 m / 0.35 rad, 15 %;
# without CAPS: 0.60 m / 0.24 rad, 20 %; policy_delay 1: 0.63 m / 0.29 rad, 20 %; learning rate 3e-4: 0.90 m / 0.27
# rad, 30 %. Not kept.
# Session 30 (session scripts; docs/learning.md has the table): that run's actor fine-tuned against its frozen critic
# raised Q on its own states from 9.0 to 11.5 and flew no better (0.60 m -> 0.56-1.07 m, up to 5 of 16 crashes); the
# critic's action gradient is 5-10 times the true one measured by perturbed rollouts, as on Hexacopter-Hover, which
# learns. control_hz 25 with gamma 0.96: 0 %, 0.49 m (wrench) and 1.25 m (rotors). Under the wrench interface a level
# setpoint is learned (seeds 0 / 1: 100 % success, 5.0 / 8.4 cm, strict 0 %; also from the task's spread of initial
# attitude errors, 8.3 cm), the task's random tilted setpoint is not: gravity compensated in the present attitude
# (a zero force action asks for R^T m g e3) with body-axes errors 0.59 m, with the rotation blocks hidden 0.47 m
# (10 %), observed in the setpoint's frame (R_d^T e, R_d^T R, R_d as I) 0.16 / 0.11 m and 5 / 15 % on seeds 0 / 1.
# That with the Hexacopter-Hover recipe below (CAPS, 8 gradient steps, error saturated at 0.25 m, 5 s episodes,
# the precision phase) hovers: seeds 0-3, 85 / 85 / 80 / 95 % success, 2.1-6.4 cm, every
# failure a crash (5-20 %); with final: 1.0, seed 0, 90 %, 2.5 cm. Built into the env in session 31 and shipped
# (the rwvtol/TiltQuad-Hover-v0 entry at the end).
# On Hexacopter-Hover the recipe ran 600k steps until session 23 (below): the same settings to 600k steps
# (curriculum until 0.25) took seed 0 to 100 % strict success, 5.8 mm / 0.0012 rad, in 812 s, and seeds 1 and 2 to
# 100 % strict, 1.2 and 1.7 cm, in about 750 s each (20 evaluation episodes each). The held-out evaluations on the
# way swing (seed 1: 69 % success at 450k, 0 % at 500k), so select_best matters. Both Hover envs now train 300k
# steps with the smooth-action terms (&caps_hover).
# The reward's precision kernel, attitude weight 1.0 and the initial-state curriculum are those of ppo.yml's
# precise hover recipe.
default:
  n_envs: 16
  n_timesteps: 300000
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
  curriculum: {start: 0.1, until: 0.5}
  env_kwargs: {reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}}
  # the best of the snapshots taken every 50k steps, on 16 held-out episodes (seeds 20000..)
  select_best: {episodes: 16}
  eval_freq: 50000
  checkpoint_freq: 100000
rwvtol/Hexacopter-Hover-v1:
  # twice the default budget buys precision (300k: 4.8 cm over 5 seeds, strict success 0 %); the full initial
  # states from 25 % of it
  # With the saturated position error in the observation as well (position_error_limit: 0.5; 2026-12-21), 300k
  # steps, curriculum until 0.5, seeds 0-4, 20 evaluation episodes each: success 100 %, strict 0 %, 3.5 / 5.4 /
  # 4.3 / 6.7 / 4.3 cm, 0.056 / 0.082 / 0.020 / 0.005 / 0.017 rad: no precision gain at 300k; not kept.
  # Session 22, 300k steps, 20 evaluation episodes each: CAPS alone (action_smoothness as on Helicopter-Hover,
  # curriculum until 0.5, snapshots every 25k on 32 episodes), seeds 0 / 1: 100 / 5 % success, 5.9 / 16.8 cm; the
  # whole Helicopter-Hover recipe, seeds 0-3: 100 % each, strict 0 / 100 / 0 / 100 %, 3.0 / 1.96 / 2.56 / 1.13 cm,
  # 0.006-0.015 rad (a lead; seed 4 untried); that with integral_observation, seed 0: 95 %, 5.8 cm. Not kept.
  # Session 23 (2026-12-22), on that lead: the error saturated at 0.25 m instead (seeds 0 / 2: 2.04 / 2.79 cm,
  # strict 15 / 0 %). The steady offset of a snapshot is the same in every episode (seed 0: -1.2 / -1.4 / -0.8 cm
  # in x / y / z, 0.05 cm spread over 16 episodes) but wanders between snapshots (seed 0: 4.6 / 2.0 / 2.5 / 3.0 /
  # 1.3 cm at 200k-300k). A precision phase as PPO's (the last 20 % of the steps from near the hover, scale 0.1,
  # at a held learning rate of 1e-4) gave the selection snapshots near the hover to choose from: the recipe below, 300k
  # steps, seeds 0-4, 20 evaluation episodes each (seeds 10000..): success 100 % and strict 100 % on each,
  # median final errors 0.50 / 1.77 / 0.41 / 1.16 / 0.89 cm, 0.0008-0.0145 rad, action change 8.8e-4 to 1.0e-3
  # a step (the 600k-step agents before it: 0.6-1.7 cm, action change 0.147); snapshots from 250k-300k steps;
  # 1,073-1,172 s a run with two sharing the cores. The 600k-step recipe before it: n_timesteps 600000,
  # curriculum {start: 0.1, until: 0.25}, the defaults otherwise.
  <<: &caps_hover
    train_episode_steps: 500
    gradient_steps: 8
    eval_freq: 25000
    select_best: {episodes: 32}
    action_smoothness: {temporal: 1.0, spatial: 1.0, sigma: 0.05}
  curriculum: {start: 0.1, until: 0.5, final: 0.1, final_from: 0.8, final_learning_rate: 0.0001}
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    position_error_limit: 0.25
rwvtol/Helicopter-Hover-v0:
  # The helicopter learns more slowly (its tail rotor sets the yaw): with 4 gradient steps per batched step
  # seed 0 ended 17.8 cm / 0.128 rad off (a 0.145 rad yaw offset), 0 % success, 5 % crashes; with 8 (UTD 0.5)
  # 100 % success, 8.4 cm / 0.005 rad at 300k, RMS 0.27 m. At 300k steps the recipe was seed-fragile: 100 / 50
  # / 55 / 0 / 0 % success over seeds 0-4 (two seeds 8-12 cm off, two crashing in 15-40 % of episodes). At 600k
  # steps with the full initial states from 25 % of the run (as Hexacopter-Hover), 20 episodes each (seeds
  # 10000..): 100 / 100 / 100 / 70 / 100 % success, strict 0 / 100 / 0 / 45 / 0 %, final error 4.4 / 1.4 / 4.2 /
  # 2.2 / 5.6 cm; about 2,000 s a run with two runs sharing the machine.
  # Tried at 300k steps on seed 3 (0 % success at 300k with these settings), not kept: 16 gradient steps per
  # batched step (UTD 1): 0 % success, 17.9 cm, 5 % crashes, about 39 minutes
  # (42 on its clock, which includes a 3.5-minute pause); 5-step returns: 0 %, 17 cm, 15 % crashes.
  # The learning rate decaying linearly from 1e-3 (what took PPO's helicopter within 2 cm), 300k steps, seeds 3
  # and 4 (0 % each at 300k with these settings), about 19 minutes a run with two sharing: seed 3 0 %, 39 cm, 25 %
  # crashes; seed 4 95 %, 2.3 cm / 0.031 rad, 5 % crashes (strict 0 %). One seed of two; not kept.
  # With the saturated position error in the observation as well (position_error_limit: 0.5, beside the raw
  # error; 2026-12-21), 300k steps, curriculum until 0.5, seeds 0-4, 20 evaluation episodes each: success 90 / 80 /
  # 20 / 40 / 100 % (without it 100 / 50 / 55 / 0 / 0 %), 3.7 / 3.9 / 12.0 / 10.7 / 2.7 cm, crashes 10 / 15 / 5 / 0 /
  # 0 %, strict 0 %: mean success 66 % against 41 %, not 95 % on every seed; ~19 minutes a run, two sharing.
  # On top of that (2026-12-21, session 18), 300k steps, seed 2 (20 % success above), 20 evaluation episodes:
  # gamma 0.995 (a 2 s horizon instead of 1 s, as PPO's): 0 % success, 14.2 cm / 0.25 rad, 15 % crashes (its
  # held-out error reached 0.13 m at 150k steps and grew to 0.20 m at 300k); target-policy smoothing noise 0.05
  # (clip 0.1) instead of SB3's 0.2 (0.5), which smooths the critic over ±0.04 rad of flapping: 20 % success,
  # 15.3 cm, 15 % crashes. Neither kept. The mean held-out returns (evaluations.npz) of the five seeds above
  # from 250k to 300k steps: 348 -> 528, 357 -> 361, 342 -> 391, 333 -> 271, 413 -> 519 (seeds 0-4): still rising
  # on three at the budget's end.
  # 5 s training episodes (train_episode_steps: 500, session 19; the held-out evaluations keep 10 s), 20 evaluation
  # episodes a seed (seeds 10000..): on top of the saturated-error recipe at 300k steps, seeds 0-3, success 100 % on
  # each but 9.1 / 4.9 / 9.9 / 4.4 cm and 0.008 / 0.009 / 0.095 / 0.061 rad, strict 0 %, and on the benchmark's 20
  # episodes 100 / 100 / 85 / 95 % with 0 / 0 / 10 / 5 % crashes; on the 600k recipe then shipped, seeds 0-4:
  # success 100 % on each (its shipped seeds 100 / 100 / 100 / 70 / 100 %), 4.3 / 5.0 / 6.7 / 6.4 / 4.1 cm (4.4 /
  # 1.4 / 4.2 / 2.2 / 5.6), strict 0 % on each (0 / 100 / 0 / 45 / 0), 100 % on each seed on the benchmark's 20
  # episodes. More reliable, less precise: recorded, not kept (docs/learning.md).
  # The 300k-step variant above (saturated error, 5 s training episodes) with the error saturated at 0.25 m
  # instead of 0.5 m (what made PPO's tilted hover precise; session 20), seeds 2 and 3: 0 / 5 % success on the
  # benchmark's 20 episodes, 13 / 29 cm, RMS 0.54 / 0.47 m (at 0.5 m: 85 / 95 %): the slower approach costs TD3
  # the hover within 300k steps; not kept. 5 s episodes at 0.5 m, seed 4 (session 20): 100 % on its evaluation
  # episodes (4.0 cm), 95 % on the benchmark's (5 % crashes). 3 s episodes (train_episode_steps: 300) at 0.5 m,
  # seeds 2 / 3 / 4 on the benchmark's 20 episodes: 100 / 0 / 80 % success (crashes 0 / 35 / 20 %), 6.3 / 14.4 / 2.1
  # cm: seed 2 fixed (85 % at 5 s), seed 3 lost; not kept (seeds 0 and 1 stopped unfinished).
  # Since session 21: the 300k variant above (saturated error at 0.5 m, 5 s training episodes), held-out snapshots
  # every 25k steps on 32 episodes (was 50k / 16), and CAPS's smooth-action terms in the actor's loss
  # (action_smoothness, rwvtol_gym/smooth_td3.py). Without CAPS, seeds 2 and 3 of this variant reached 85 / 95 %
  # (strict 0 %, 9.9 / 4.4 cm, 10 / 5 % crashes) on the benchmark's 20 episodes: the finer selection alone changed
  # nothing. With it (a prototype of the same update): 95 / 100 %, strict 95 / 95 %, 1.96 / 1.50 cm, 0.015 / 0.014
  # rad, and an action change per step of 8.5e-4 against plain TD3's 0.06-0.21.
  # This recipe, seeds 0-4, retrained with train.py and shipped (session 22, 2026-12-22; 15-18 minutes a run
  # with two sharing the cores): on the 20 evaluation episodes (seeds 10000..) success 100 / 95 / 100 / 100 / 100 %,
  # strict 0 / 0 / 100 / 100 / 100 %, median final errors 2.71 / 2.20 / 1.96 / 1.50 / 1.19 cm, 0.009-0.017 rad;
  # seeds 2 and 3 repeat the prototype's figures. On the benchmark's episodes: success 100 % [97 %, 100 %], strict
  # 63 % [0 %, 98 %], 1.9 cm [1.3, 2.5], RMS 0.287 m, action change 8.7e-4 (the 600k-step agents before it: 97 %,
  # 8 %, 3.8 cm, 0.286 m, 0.17).
  # Session 23: this recipe with the hexacopter's precision phase (curriculum final 0.1 from 0.8, learning rate 1e-4
  # there), seeds 0-4, 20 evaluation episodes each: success 95 / 100 / 100 / 100 / 100 %, strict 0 / 100 / 100 / 100 /
  # 100 %, 3.68 / 0.69 / 0.62 / 1.63 / 0.83 cm (shipped: 2.71 / 2.20 / 1.96 / 1.50 / 1.19), seed 0 a steady 3.7 cm in
  # y and 5 % crashes; 17-30 minutes a run beside other work. Four seeds within 2 cm (shipped: three).
  # Retrained in session 24 (the same figures to the digit; 1,204-1,291 s a run, two sharing) and run through the
  # benchmark's 20 episodes (seeds 50000..): success 93 % [85 %, 100 %] (shipped 100 % [97 %, 100 %]), strict 92 %
  # [32 %, 98 %] (63 %), 1.05 cm (1.89), but 6 % of the episodes crashed (1 %), seeds 0 and 2 in 3 of 20 each (tilt
  # limit or out of bounds after 1.5-4 s). On 100 fresh episodes a seed (60000..) crashes 9 / 7 / 8 / 7 / 2 %
  # (the shipped seeds 0 / 4 / 2 / 4 / 0 %). select_best picks seeds 1-4's snapshots from the phase (250k-300k),
  # seed 0's from before it (225k). Not shipped. The phase's initial-state scale, seeds 0 and 2 (the same runs up to
  # 240k; 20 evaluation / the benchmark's 20 / 100 fresh episodes): scale 0.5 (final: 0.5), seed 0 selects the same
  # 225k snapshot, seed 2 1.36 cm with 0 / 20 / 6 % crashes; scale 1.0 (final: 1.0, only the learning rate held at
  # 1e-4 from 240k), seed 0 3.07 cm (strict 0 %) with 0 / 0 / 2 % crashes, seed 2 0.90 cm with 0 / 10 / 2 % (scale
  # 0.1: 0.62 cm, 0 / 15 / 8 %; shipped seed 2: 1.96 cm, 2 % on the 100). Near-hover starts in the phase cost seed 2
  # the far initial states; the held rate alone keeps them. Scale 1.0, seeds 1 and 3: 1.34 / 1.74 cm, crashes 0 / 0 / 1
  # and 0 / 0 / 2 % (shipped: 2.20 / 1.50 cm, 5 / 0 / 4 and 0 / 0 / 4 %); seed 4: 1.02 cm, 0 / 0 / 2 % (shipped 1.19
  # cm, 0 % on the 100). The lead for the next shipment.
  # Shipped in session 25 (the recipe below: scale 1.0, the learning rate held at 1e-4 over the last 20 %): seeds 0-4
  # retrained with train.py, the same figures to the digit (3,362-3,420 s a run, all five sharing the two cores). On
  # the benchmark's episodes: success 100 % [93 %, 100 %], strict 95 % [32 %, 100 %], 1.37 cm [0.98, 2.49], RMS
  # 0.293 m, action change 8.5e-4, 2 % crashes (seed 2, 2 of 20); on 100 fresh episodes a seed (60000..) crashes
  # 2 / 1 / 2 / 2 / 2 % (the recipe before: 0 / 4 / 2 / 4 / 0 %), seed 0 a steady 3.07 cm off (strict 0 %).
  # With integral_observation: true as well (session 25), seed 0: 15 % success, 15.5 cm / 0.073 rad, 5 % crashes on
  # its 20 evaluation episodes (held-out episodes 519 steps long at 100k, the recipe's 1,000); not kept.
  # Seed 0, one change each (session 25, 20 evaluation episodes): action_smoothness spatial 0.3, 100 %, 3.23 cm (the
  # offset moved to one axis, not away); final_from 0.6, 55 %, 9.9 cm. Not kept.
  # Held-out snapshots every 5k steps instead of 25k (session 26, seeds 0 and 2; the training is unchanged: the
  # losses of progress.csv and the shared held-out evaluations match the shipped runs' to the digit): seed 0's best
  # is still its 300k snapshot (held-out 3.07 cm; its 5k snapshots in the phase 4.3-10.6 cm); seed 2's becomes 270k
  # (strict 100 % held-out), no crash on the benchmark's 20 episodes (shipped: 2) but 5 % on 100 fresh ones
  # (shipped: 2 %). Not kept.
  # Session 27: the actor without the raw position error (policy_kwargs.actor_hidden: [position_error],
  # PrivilegedCriticTD3Policy: it acts on the error saturated at 0.5 m, the critics see both, as PPO's
  # Hexacopter-Hover recipe), 20 evaluation episodes: seed 0 100 %, strict 0 %, 2.18 cm / 0.0202 rad (shipped
  # 3.07 cm / 0.0034 rad; now a steady yaw offset of 20 mrad and -1.0 / -1.5 / -1.2 cm in x / y / z), seed 2 100 %,
  # strict 100 %, 1.25 cm / 0.013 rad (shipped 0.90 cm); 1,011-1,109 s a run, two sharing. On seed 0 with the error
  # saturated at 0.25 m as well: 95 % (one crash), 1.54 cm but 0.089 rad (select_best took the 175k snapshot); with
  # precision_scale 30 instead: 100 %, 3.39 cm / 0.013 rad. Strict 0 % on seed 0 in each; not kept.
  # With the attitude error saturated at 0.1 rad as well (a session-script prototype of the env option
  # attitude_error_limit), seed 0: beside the raw attitude error, 100 %, 3.46 cm / 0.0070 rad; with the raw
  # attitude error hidden from the actor too (actor_hidden: [position_error, attitude_error]), 100 %, 2.91 cm /
  # 0.0012 rad (the offset now -2.8 cm in y). That with the position error saturated at 0.25 m (env options
  # position_error_limit 0.25, attitude_error_limit 0.1), seeds 0-4, 20 evaluation episodes each: success 100 / 100 /
  # 100 / 95 / 100 %, strict 100 / 0 / 100 / 0 / 0 %, 1.83 / 6.98 / 1.49 / 5.59 / 5.10 cm, 0.002-0.013 rad, no crash
  # (seeds 0 and 2 on 100 fresh episodes, 60000..: 0 crashes, strict 100 %, 1.83 / 1.49 cm); 1,071-1,687 s a run
  # (three sharing the cores for seeds 1, 3, 4). Two seeds within 2 cm against the shipped four; not kept.
  # Session 28, seed 0 (checkpoints every 5k steps; the held-out evaluations match the shipped run's to the digit):
  # the actor's weights averaged over the phase end 7.39 cm (240k-300k) and 5.64 cm (270k-300k) off, since the
  # snapshots' offsets keep their sign (x < 0, z > 0); the critic's value Q1(s, pi(s)) around the steady hover peaks at
  # -3.8 cm in x and +3.4 cm in z (shipped seed 1: within 0.4 cm of zero). Target-policy noise 0.05 (clip 0.1) in the
  # phase, seeds 0 / 3: 3.10 cm / 0.015 rad, 0.92 cm / 0.031 rad, strict 0 % each; 16 gradient steps in the phase,
  # seed 0: 4.50 cm / 0.016 rad. Not kept.
  # Session 28: the same schedule to 240k but 450k steps (n_timesteps 450000, curriculum until 1/3, final_from 8/15:
  # a 210k-step phase; the runs match the 300k-step ones to the digit up to 300k), seeds 0-3, 20 evaluation episodes
  # each: select_best takes 350k / 350k / 400k / 250k, strict 100 % on each, 1.16 / 1.20 / 1.18 / 1.74 cm,
  # 0.005-0.013 rad; on 100 fresh episodes (60000..) crashes 1 / 5 / 0 / 2 %; 1,789-2,096 s a run, two sharing.
  # Shipped in session 29 (the recipe below): seeds 0-4 retrained with train.py, seeds 0-3 the same figures to the
  # digit, seed 4 its 250k snapshot (the one shipped before: 1.02 cm / 0.0032 rad, strict 100 %); 1,597-1,731 s a
  # run, two sharing. On the benchmark's episodes: success 100 % [100 %, 100 %], strict 100 % [97 %, 100 %], 1.18 cm
  # [1.06, 1.58], RMS 0.287 m, action change 8.3e-4, no crash; on 100 fresh episodes a seed crashes 1 / 5 / 0 / 2 / 2 %
  # (the 300k-step recipe: 2 / 1 / 2 / 2 / 2 %). The 300k-step recipe before it: n_timesteps 300000 (the default),
  # curriculum {start: 0.1, until: 0.5, final: 1.0, final_from: 0.8, final_learning_rate: 0.0001}.
  <<: *caps_hover
  n_timesteps: 450000
  # until 1/3 and final_from 8/15 of 450k keep the 300k recipe's schedule to 240k (full initial states from 150k,
  # the learning rate held from 240k): the precision phase lasts 210k steps instead of 60k
  curriculum: {start: 0.1, until: 0.3333333333333333, final: 1.0, final_from: 0.5333333333333333,
               final_learning_rate: 0.0001}
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    position_error_limit: 0.5
rwvtol/TiltQuad-Hover-v0:
  # Session 31: the session-30 prototype built into the env as options (action_interface: wrench, a body wrench
  # with gravity compensated in the present attitude through the static allocation; observation_frame: setpoint,
  # the errors and the attitude observed in the setpoint's axes), on the Hexacopter-Hover recipe with the
  # helicopter's full-scale starts in the last 20 % (final: 1.0) and the attitude error saturated at 0.1 rad
  # beside the raw one (attitude_error_limit). Seed 2, 20 evaluation episodes (seeds 10000..): the prototype's
  # recipe (final: 0.1, no saturated attitude error) 80 % success, 3.44 cm / 0.025 rad, four crashes; final: 1.0
  # 95 %, 2.49 cm / 0.041 rad; that with the torque action scaled 0.5 N m instead of 1 N m 95 %, 4.04 cm /
  # 0.045 rad (not kept); that with attitude_error_limit 0.1 (this recipe) 95 %, strict 50 %, 1.99 cm / 0.012 rad.
  # This recipe on seeds 0-4, the same episodes: success 90 / 90 / 95 / 90 / 90 %, strict 0 / 0 / 50 / 35 / 30 %,
  # median final error 6.17 / 4.09 / 1.99 / 2.36 / 3.22 cm and 0.025 / 0.027 / 0.012 / 0.018 / 0.014 rad; every
  # failure a crash in the first 2.5 s (episode 10018 on four seeds); 1,408-1,994 s a run, two or three sharing the
  # cores. Short of 95 % and of 2 cm (docs/learning.md). The full initial states from 75k steps instead (curriculum
  # until 0.25), seeds 0 / 1: 90 / 0 % success, 2.48 / 14.7 cm, 0.027 / 0.223 rad, 2 / 1 crashes; not kept.
  # Session 32: the same recipe for 500k steps (its schedule's fractions unchanged: full-scale starts from 250k, the
  # precision phase's learning rate from 400k), a 500k-transition buffer. Four of the five 300k seeds chose their last
  # snapshot, and their held-out errors were still falling. On 200 episodes (seeds 30000..30199) the 300k seeds
  # succeed 94.5-96 %, strict 0-28.5 %, 2.5-6.1 cm / 0.016-0.028 rad; the 500k seeds 0 / 1 / 3 (the others in
  # docs/learning.md) 91.5 / 96 / 91.5 %, strict 61.5 / 77 / 77 %, 1.72 / 1.48 / 0.93 cm, 0.011 / 0.008 / 0.012 rad:
  # within the precision targets, for a few more crashes from the far starts. 2,208-3,045 s a run, two or three sharing.
  # Session 33 (shipped, first tried on seeds 0 / 3 in session 32): the raw position error hidden from the actor
  # (policy_kwargs.actor_hidden: [position_error], PrivilegedCriticTD3Policy; the actor acts on the error saturated
  # at 0.25 m, the critics see both). Seeds 0-4, 20 evaluation episodes: success 100 / 100 / 95 / 95 / 90 %, strict
  # 100 / 100 / 95 / 90 / 85 %, 0.95 / 0.59 / 0.83 / 0.97 / 1.02 cm, 0.007-0.013 rad. On the 200 episodes: 99 / 94.5 /
  # 98.5 / 96 / 98.5 % success (without it 91.5 / 96 / 99 / 91.5 / 96.5 %), crashes 1 / 5.5 / 1.5 / 4 / 1.5 % (8.5 / 4 /
  # 1 / 8.5 / 3.5 %), strict 99 / 91.5 / 92.5 / 81.5 / 93.5 %, 0.71-1.11 cm. The crashes no longer gather in the far
  # starts (farthest quartile of initial distance 2.4 % of episodes, the others 2.0-3.6 %; without it, seeds 0 / 1 / 3:
  # 15.3 % against 3.3-4.7 %) but in the largest initial attitude errors (6.4 % against 0.8-2.8 %). 3,082-3,109 s a
  # run, two or three sharing the cores.
  # Tried in session 33, not kept: the raw attitude error hidden from the actor as well (actor_hidden: [position_error,
  # attitude_error]; the actor sees it saturated at 0.1 rad), seeds 0-3. 20 evaluation episodes 100 % each, strict
  # 45 / 95 / 95 / 100 %, 2.39 / 1.45 / 1.01 / 0.81 cm; on the 200 episodes 96.5 / 95 / 97.5 / 98 % success (this
  # recipe 99 / 94.5 / 98.5 / 96 %), 26 crashes in 800 episodes (24), strict 44.5 / 75.5 / 90 / 97.5 %, seed 0 2.18 cm
  # off. No fewer crashes, and seed 0 outside 2 cm. 1,621-1,737 s a run, two sharing.
  # Session 34: the crashes are lost attitudes where the static allocation clips the tilts it asks for (in the 27
  # crashes of seeds 0-4 on the 200 episodes the desired tilts lay beyond the stops in a median 68 % of the steps,
  # against 8-10 % early in the other episodes), which realises another torque than the actor asked for. Flown
  # through action_interface: wrench_prioritised (the sideways force scaled back into the stops first), the same
  # policies crash in 0 / 0.5 / 1 / 0 / 0.5 % of the 200 episodes (27 -> 4 in 1,000) and succeed in 99-100 %; their
  # 300k checkpoints in 98-100 % (52 -> 8 crashes). Trained through it (this entry with that one change), seeds 0-3:
  # 96.5 / 93.5 / 94.5 / 90 % on the 200 episodes, 51 crashes in 800 against this recipe's 24; not kept. The 300k
  # schedule with the hidden error (n_timesteps and buffer_size 300000: full-scale starts from 150k), seeds 0-2:
  # 85 / 90 / 85 % on the 20 evaluation episodes, 94.5 / 91 / 95.5 % on the 200; not kept (docs/learning.md).
  <<: *caps_hover
  n_timesteps: 500000
  buffer_size: 500000
  # the actor acts on the position error saturated at 0.25 m alone; the critics see the raw error too
  policy_kwargs: {net_arch: [128, 128], actor_hidden: [position_error]}
  curriculum: {start: 0.1, until: 0.5, final: 1.0, final_from: 0.8, final_learning_rate: 0.0001}
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    position_error_limit: 0.25
    attitude_error_limit: 0.1
    action_interface: wrench
    observation_frame: setpoint
