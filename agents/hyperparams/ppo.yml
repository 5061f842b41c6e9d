# PPO hyperparameters keyed by env id; each id's entries override `default:`.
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
# Per-env budgets: the Hexacopter hovers after 1M steps; the tilted-pose TiltQuad task, the helicopter and the
# tracking tasks need longer (measured: at 1M steps they hovered 15-30 cm off or left the flight volume).
rwvtol/Hexacopter-Hover-v1:
  <<: &precise_hover
    # The precise, seed-robust recipe (issue 13). Measured on Hexacopter-Hover (20 evaluation episodes, seeds
    # 10000..): the defaults above end 4-12 cm off with 5-100 % success depending on the training seed (seed 7:
    # 5 %, 11.7 cm, a steady 0.13 rad yaw offset). What fixed it, one change at a time on the bad seeds:
    # - reward precision kernel (0.5·exp(-c) + 0.5·exp(-10c)): seed 7 to 75 %, still 9 cm: the wide kernel
    #   alone hardly separates 1 cm from 5 cm;
    # - gSDE exploration (state-dependent noise held 8 steps, log_std -3) and an initial-state curriculum
    #   (half-widths from 10 % to 100 % over the first quarter): seed 7 to 1.5 cm, 100 % strict success. White
    #   Gaussian noise on rotor speeds averages out through the motor lag, so it hardly explores the constant
    #   biases that set the hover offset; the curriculum spares the first half-million steps of crashes;
    # - attitude weight 1.0 (from 0.5) and 3M steps: seed 1 from 5 cm / 0.03 rad yaw to 7 mm / 0.001 rad.
    # Over five fresh seeds these changes alone (before select_best, below) were not seed-robust (strict success
    # 0-50 % per seed, median final error 2.0-4.2 cm). Tried and not kept: linear LR decay helps seeds 0 and 2 (85 % ->
    # 100 %, 5.6 -> 2.0 cm) and hurts seed 1 (0.74 -> 3.5 cm), kept for the fewer crashes; precision 0.75 / scale 20
    # (seed 1: 60 % success); integral_observation (seeds 0 / 3: 4.6 / 3.3 cm, no better).
    # Half the budget (1.5M steps, the same schedule scaled; five seeds, 20 evaluation episodes each) to shorten the
    # time to hover: 100 % success on every seed, but median final errors 1.6 / 4.4 / 1.6 / 5.1 / 4.1 cm against
    # 1.2 / 2.1 / 2.0 / 0.8 / 2.0 cm at 3M, and only seed 0 met 2 cm / 0.02 rad in its held-out evaluations (after
    # 144 s): the 3M budget is what buys the precision. Five epochs per update instead of ten (the update is ~60 %
    # of a run's time): seeds 0 and 1 were still 1.4 / 1.7 m off on their held-out episodes at 700k steps, where
    # ten epochs were at 7.4 / 9.2 cm (stopped there; not kept).
    n_timesteps: 3000000
    learning_rate: linear_0.0003
    use_sde: true
    sde_sample_freq: 8
    policy_kwargs: {net_arch: [64, 64], log_std_init: -3.0, activation_fn: tanh}
    curriculum: {start: 0.1, until: 0.25}
    env_kwargs: {reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}}
    # Ship the best snapshot on 16 held-out episodes (seeds 20000..), judged every 100k steps: the offset wanders
    # from update to update (0.7-11 cm across one run's evaluations), and the last one was never the best.
    select_best: {episodes: 16}
    eval_freq: 100000
  # The precision phase (curriculum.final*): from 86 % of the run (3.0M of 3.5M steps) episodes start at 10 % of
  # the initial-state half-widths and the learning rate holds at 1e-4. Found on two retrains of seeds 1 and 2 (3M
  # steps, checkpoints every 50k): their hold offsets stayed at 2.5-7.6 and 4.8-15 cm over the last million
  # steps; averaging 5 or 10 consecutive snapshots' weights did not shrink them (4.4-7.3 and 5.8-14 cm), the last
  # snapshot's observation statistics moved nine of ten late snapshots by under 2 cm (one from 14 to 5.6 cm), and
  # the exploration noise did not explain them (the stochastic policy's mean offset was as large). Fine-tuning the 3M models for 500k steps (16 held-out episodes, seeds 20000..)
  # at scale 0.1 and 1e-4 took seed 1 from 2.5 to 0.7-1.5 cm and seed 2 from 14 to 3.3 cm; at full scale
  # (same rate and steps) to 1.1-2.1 and 8-13 cm; at scale 0.1 with the recipe's decayed rate (5e-5 to 0 from
  # 2.5M) not at all (2.8 and 6.8 cm). Over five seeds with this recipe (20 evaluation episodes each): strict
  # success 95 / 100 / 95 / 95 / 45 %, median final error 1.3 / 1.7 / 1.7 / 1.0 / 2.2 cm, but only seed 0's shipped
  # snapshot comes from the phase, and its held-out error fell in the phase on one seed of five (see docs/learning.md).
  # Tried and not kept (2026-12-21, the helicopter's gain from a longer decaying schedule): 5M steps, the phase
  # from 90 % (4.5M), all five seeds. On the 20 evaluation episodes strict 100 / 90 / 80 / 95 / 100 %, 1.6 / 1.3
  # / 1.2 / 1.4 / 0.9 cm (seed 4 from 2.2 cm), but on 100 fresh episodes a seed (60000..60099) 0 / 34 / 8 / 11 /
  # 6 % of them crashed (these agents: 4 / 3 / 0 / 0 / 1 %); seeds 1-4 shipped snapshots from 3.4M-3.8M steps,
  # before the phase. In seed 1's run the held-out success fell from 16 of 16 (1.6M-2.4M steps, 4-9 cm, none
  # strict) to 8-15 of 16 from 2.9M on, and select_best's grade (2 strict, 1 loose, 0 failed) ranked its 3.5M
  # snapshot (13 strict, 3 failed) above the safe, less precise ones.
  # The actor acts on the position error saturated at 0.5 m (2026-12-21: position_error_limit 0.5 appends the
  # saturated block; actor_hidden hides the raw error from the actor, PrivilegedCriticPolicy), and the critic sees
  # both. Why: these policies were low-gain near the setpoint, so the hold offset wandered by centimetres from
  # one update to the next. The observation statistics of the raw error (std 0.45-0.85 m, from initial states up to
  # 1 m off) make a centimetre a tiny input; the saturated block's std is 0.13-0.18 m, and the gain |da/de_p| at
  # the end of an episode went from 1.5 / 2.3 to 4.1 / 4.5 per m (seeds 4 / 1). Five seeds, 20 evaluation episodes
  # each (seeds 10000..): strict success 100 / 100 / 100 / 95 / 100 %, median final error 0.60 / 0.67 / 1.13 / 0.98
  # / 0.55 cm, no crash (the recipe before: 95 / 100 / 95 / 95 / 45 %, 1.3 / 1.7 / 1.7 / 1.0 / 2.2 cm). On 100
  # fresh episodes a seed (60000..60099): strict 99 / 100 / 100 / 98 / 100 %, 0.38-1.13 cm, crashes 1 / 0 / 0 / 1 / 0
  # % (before: 96 / 97 / 83 / 94 / 30 %, 1.0-2.2 cm, crashes 4 / 3 / 0 / 0 / 1 %). select_best shipped snapshots
  # from 0.8M-3.5M steps; 391-453 s a run with two sharing the cores (7,700-9,000 env-steps/s over the run).
  n_timesteps: 3500000
  curriculum: {start: 0.1, until: 0.25, final: 0.1, final_from: 0.86, final_learning_rate: 0.0001}
  policy_kwargs: {net_arch: [64, 64], log_std_init: -3.0, activation_fn: tanh, actor_hidden: [position_error]}
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    position_error_limit: 0.5
rwvtol/Helicopter-Hover-v0:
  # The defaults with the hexacopter's reward, 5M steps at a decaying rate, and the best snapshot on held-out episodes. The
  # hexacopter's full precise recipe (gSDE, log_std -3, curriculum, precision kernel, attitude 1.0) was tried on
  # seeds 0-2: seed 0 2.1 cm (50 % strict),
  # but seeds 1 and 2 degraded once the curriculum reached the full initial states (seed 2: 14 cm at 0.6M steps,
  # 80-90 cm from 1.5M on), so their best snapshots were early and imprecise (5.7 and 10.6 cm). The
  # position-error integral in the observation (integral_observation, which fixed Helicopter-Track's offsets) was
  # tried on seeds 0-3 (20 evaluation episodes each, seeds 10000..; 10-14 minutes a run with four sharing):
  # strict success 60 / 0 / 0 / 15 % and median final error 1.8 / 5.4 / 3.5 / 3.7 cm against the defaults'
  # 10 / 70 / 100 / 0 % and 6.1 / 1.9 / 1.0 / 4.0 cm: two seeds better, two worse; not kept.
  # This recipe adds only the hexacopter's reward (precision kernel, attitude weight 1.0; not its gSDE, noise or
  # curriculum), and runs 5M steps with the learning rate decaying linearly from 3e-4 to 0. The kernel alone
  # (seeds 0-2, 3M steps) brought the position in (1.5 / 1.7 / 3.5 cm) but left two seeds holding a steady yaw
  # offset (0.041 / -0.033 rad; roll, pitch and the cyclic at trim): hover is the same at any yaw, so only the
  # attitude term of the reward asks for it. With both over 3M steps at a constant 3e-4 (the recipe of
  # 2026-12-20), seeds 0-4 on their 20 evaluation episodes: success 100 % each, strict 35 / 100 / 100 / 0 / 90 %
  # (the defaults: 10 / 70 / 100 / 0 / 0 %), median final error 2.8 / 1.1 / 0.5 / 2.7 / 1.4 cm (6.1 / 1.9 / 1.0 /
  # 4.0 / 1.5), no crash (10 / 5 / 0 / 0 / 0 %). Seeds 0 and 3 stayed at 2.6-2.8 cm, their runs unsettled at 3M
  # steps (held-out errors 4.6-6.5 cm in the last three evaluations, 2.6-2.7 at best; the policy std still
  # shrinking, 0.063 / 0.072 near the end). Over 5M steps with the decaying rate
  # (this recipe): strict 100 / 80 / 100 / 100 / 90 %, 0.99 / 1.37 / 1.20 / 0.81 / 1.91 cm, RMS error 0.242 /
  # 0.266 / 0.207 / 0.220 / 0.246 m (0.308 / 0.246 / 0.216 / 0.284 / 0.256), shipped snapshots from 2.6M-4.2M
  # steps; seed 4's held-out error went from 1.9-5.6 cm at 1.9M-3M steps to 4.8-9.7 cm over the last 1.5M (its
  # 2.8M snapshot ships). 8.5-12 minutes a run with two sharing the cores (the host's load varied).
  # Tried on the 3M-step recipe's two imprecise seeds, 0 and 3, and not kept: the hexacopter's precision phase
  # (3.5M steps, from 3.01M at scale 0.1 and 1e-4): held-out errors 3.2-5.9 and 4.0-7.1 cm in the phase, against
  # 2.6 and 2.7 cm for the snapshots chosen before it (select_best shipped the same 2.0M and 2.7M ones). With the
  # position-error integral in the observation as well: 4.5 and 17.5 cm (strict 10 and 0 %, success 90 and 20 %)
  # on the evaluation episodes. A narrower kernel (precision_scale 30, all five seeds): strict 40 / 100 / 60 / 65
  # / 40 %, 2.7 / 0.7 / 1.8 / 1.9 / 2.2 cm, more even across seeds (no seed at 0 %) but no better on the whole
  # (mean strict 61 % against 65 %; seed 2 from 0.5 to 1.8 cm).
  n_timesteps: 5000000
  learning_rate: linear_0.0003
  select_best: {episodes: 16}
  eval_freq: 100000
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
# The hexacopter's precise recipe on the tilted-pose TiltQuad hover (issue 13).
rwvtol/TiltQuad-Hover-v0:
  # Holding a random tilted pose. Before the precise recipe (defaults, 3M steps) the agent froze its tilts
  # 0.13 rad off the setpoint (25 % success); a wider net, smaller initial noise and attitude weight 1.0
  # reached 35 % at 4M steps and plateaued there (attitude 3.0 / position 2.0: 5 %). The precise recipe took five
  # seeds to 30 / 85 / 85 / 60 / 95 % success (20 evaluation episodes each, seeds 10000..), every one ending with
  # its tilts frozen 3-13 cm from the pose: a steady offset. With the integral of the position error in the
  # observation (integral_observation, the information an integrator gives the rivals) the same seeds reached
  # 100 / 95 / 95 / 85 / 85 % (median final error 3.3-6.3 cm, 0.023-0.037 rad), 11-12 minutes a run with two sharing the machine.
  # A lead, not yet a 5-seed recipe: fine-tuning the shipped seeds 1 and 3 for 500k steps as the hexacopter's
  # precision phase does (scale 0.1, learning rate 1e-4) took them from 5.9 / 6.5 cm and 0.057 / 0.052 rad to
  # 2.0 / 2.8 cm and 0.019 / 0.029 rad on 16 held-out episodes (seeds 20000..; strict success 0 % to 31 / 19 %).
  # This recipe makes that phase part of the run: 4.5M steps (was 4M), the last 11 % (from 4.0M) starting near the
  # pose (scale 0.1) at a held learning rate of 1e-4; every seed ships a snapshot from the phase (seed 0 from
  # 4.2M, the others their last), 12-17 minutes a run here with two sharing the cores. On 100 fresh episodes a
  # seed (60000..60099) against the 4M recipe's agents: success 82-97 % (86-95 %), strict 5-35 % (1-4 %), median final error 2.0-5.1
  # cm (4.4-5.2) and 0.015-0.022 rad (0.024-0.043), but crashes in 1-9 % of episodes (0-1 %; seed 3's nine all
  # in the first 1.4-4.5 s). Within each run the phase bought the precision (its 4.0M checkpoint on the same episodes: 2.4-7.3
  # cm, strict 1-21 %) and not the crashes (1-12 % at 4.0M already: these runs crash more than the 4M recipe's
  # selected snapshots did). The crashes come from a few initial states: of those 100 episodes, one (reset seed
  # 60092: 1.5 m off, moving away horizontally at 0.55 m/s) crashes on all five seeds and another on three; the 13 crashing
  # episodes started 1.21 m from the pose on average, the others 0.95 m; the one traced (seed 4 on 60092) is
  # violent from the first step (tilts swinging stop to stop, body rates up to 14 rad/s, tilt limit at 2.3 s). Training on
  # initial states up to 1.3 times the task's (a curriculum rising to scale 1.3 instead of 1, prototype not
  # kept; seeds 0 and 2) learned far slower: held-out 23 / 13 cm, 6 / 19 % success at 3.2M steps against these
  # runs' 5 / 6 cm, 62 / 88 % at 3M; stopped there.
  # Tried and not kept: the attitude-error integral in the observation as well (seeds 1 and 3, 4M steps): 70 /
  # 85 % success, 7.2 / 5.4 cm, 0.029 / 0.015 rad on the 20 evaluation episodes against the 4M recipe's 95 / 85 %,
  # 3.3 / 5.4 cm, 0.037 / 0.026 rad (attitude closer, position farther); tanh(e / 5 cm) and tanh(e_R / 0.05 rad)
  # in the observation beside the raw errors (to magnify the last centimetres): nothing learned by 2.8M steps
  # (held-out 1.1 and 3.9 m), stopped. The 4M recipe's policies are low-gain near the pose: ∂action/∂e_p at the
  # end of an episode 0.7-1.1 per m (TiltQuad-Track's agent: 1.9-6.6), growing with training (in the attitude-
  # integral run: 0.23 at 2M steps, 0.6-0.9 at 4M), so offsets of a few centimetres decay at ~0.5 cm/s and are
  # still shrinking at 10 s.
  # Tried on 2026-12-21 and not kept (100 fresh episodes a seed, 60000..60099, against these agents' figures):
  # - smoothness weight 0.2 (from 0.02), to damp the stop-to-stop tilt swings of the crashes, seeds 0 and 3:
  #   crashes 4 -> 3 % and 9 -> 5 %, but 69 / 82 % success (82 / 90 %), 6.9 / 5.0 cm (5.1 / 2.4 cm), 0.024 / 0.037 rad.
  # - the hexacopter's saturated position error (above), seeds 0, 1 and 3 with PrivilegedCriticPolicy: seed 0
  #   never learned (still 2.7 m off at 4.4M steps, every episode crashed), seed 1 97 -> 86 % success with 14 %
  #   crashes (3 %), 1.8 cm (3.5), 0.013 rad, seed 3 73 % (90 %), 1.9 cm but 0.067 rad. Its crashes come late (2.5-9
  #   s) from a growing tilt oscillation near the pose: the higher position gain leaves the integrating tilt
  #   actuators less margin. With the saturated error replacing the raw one for the critic too (a prototype), seed
  #   0 flew 98 % (strict 37 %, 1 % crashes, 2.2 cm, 0.011 rad), but seeds 1 and 3 began to learn at ~3M and
  #   >4M steps instead of 1.0-1.1M and ended 2.6 cm / 0.061 rad and 1.3 m off (held-out episodes); at 1.0 m
  #   instead of 0.5 m, seed 3 began at 2.0M and ended 2.4 cm / 0.039 rad.
  # Tried on 2026-12-21 (session 16) and not kept, each on 100 fresh episodes a seed (60000..60099) against these
  # agents (seed 0: 82 % success, strict 5 %, 4 % crashes, 5.1 cm, 0.022 rad; seed 1: 97 / 21 / 3 %, 3.5 cm;
  # seed 3: 90 / 24 / 9 %, 2.4 cm, 0.017 rad):
  # - tilt actions as angle commands through the rival's servo (alpha_dot = (alpha_d - alpha) / 0.05 s, clipped
  #   to the rate limit, alpha_d = action * tilt_limit; a prototype patch, not in the package), seeds 0 and 3:
  #   74 / 76 % success, strict 4 / 4 %, crashes 4 / 17 %, 6.0 / 3.5 cm, 0.022 / 0.031 rad. The integrator is not
  #   what limits these policies: without it they learn no better and crash more.
  # - the servo with the saturated error and PrivilegedCriticPolicy (the recipe of the trial above), seeds 0 and 1: seed 0
  #   had not learned by 2.4M steps (3.6 m held-out; stopped), seed 1 68 % success, 0 % crashes, 3.7 cm, 0.056 rad.
  # - 5 s training episodes (the training env truncates at 500 steps, bootstrapped; the evaluations keep 10 s),
  #   twice the recoveries from initial states per sample, seeds 0 and 3: 96 / 90 % success, strict 11 / 4 %,
  #   crashes 4 / 2 %, 3.2 / 2.8 cm, 0.019 / 0.030 rad: seed 0 better, seed 3 less precise; not a fix.
  # The crashes of seed 3 on 40 of those episodes (traced): 4 of 40 ended (three out_of_bounds at 2.6-3.0
  # s, one tilt_limit at 2.0 s) after saturating 8-14 % of their actions and reaching body rates of 15-28 rad/s in
  # the first 2 s; the 36 others saturated at most 6 % of their actions and peaked at 0.7-6.4 rad/s.
  # The recipe since 2026-12-21 (session 17) adds two things to the one above ("these agents" above are its
  # agents): a cost on the tilt angles (reward weight tilt 0.2: -0.2 * mean((alpha / alpha_max)^2), alpha_max the
  # 60 deg stop) and the hexacopter's saturated position error (position_error_limit 0.5, the actor on it, the
  # critic on the raw error too). Why the tilt cost: in the trace above the crashing episodes had their tilts at
  # the stops in 9-36 % of the first 2 s (tilt angle x step), the others mostly 0-5 %; a tilt at its stop has
  # lost one direction of its authority. Nothing in the reward held the tilts off the stops, nor picked one of
  # the family of tilt trims that hold an over-actuated pose. The tilt cost alone (a prototype patch, seeds 0 and
  # 3, 100 fresh episodes): 87 / 97 % success, no crash (4 / 9 %), but 5.2 / 4.1 cm, strict 3 / 4 %. With the
  # saturated error as well (this recipe; the saturated error without the tilt cost: one seed of three never
  # learned, one crashed in 14 %, above) every seed learned by 1.0-1.3M steps (held-out within 10 cm); on the 100 fresh episodes:
  # success 100 / 90 / 96 / 95 / 96 % (seeds 0-4), strict 51 / 52 / 32 / 27 / 34 %, median final error 1.84 / 1.74
  # / 2.39 / 2.42 / 2.27 cm and 0.013 / 0.012 / 0.012 / 0.011 / 0.016 rad, crashes 0 / 10 / 3 / 5 / 1 %. On the
  # README's table: success 95 % [92 %, 98 %] (80 % [70 %, 90 %] before), strict 32 % [15 %, 38 %] (5 %), 2.29 cm
  # (3.73), crashes 5 % (12 %). Its crashes come later (1.7-5.4 s on seed 1) and end in divergent body rates
  # (30 rad/s) or a flip more than at the stops. About 14 minutes a run, two sharing the cores.
  # Since 2026-12-21 (session 18) the recipe also raises the body-rates weight from 0.05 to 0.1, because the crashes
  # left ended in divergent body rates. On the same 100 episodes, all five seeds (0-4), against the agents without it:
  # success 99 / 100 / 94 / 97 / 97 % (100 / 90 / 96 / 95 / 96), strict 36 / 56 / 35 / 31 / 45 % (51 / 52 / 32 / 27 /
  # 34), crashes 0 / 0 / 6 / 0 / 3 % (0 / 10 / 3 / 5 / 1; means 1.8 % and 3.8 %), 1.97 / 1.70 / 2.41 / 2.08 / 1.93 cm
  # (1.84 / 1.74 / 2.39 / 2.42 / 2.27), 0.016 / 0.011 / 0.015 / 0.020 / 0.012 rad. Better on the whole, not on every
  # seed (seed 2 crashes more). On the README's table: success 95 % [85 %, 95 %], strict 27 % [12 %, 48 %], 2.70 cm
  # [2.10, 2.87], RMS 0.262 m (the rival's 0.263), crashes 5 % (the agents without it: 95 %, 32 %, 2.29 cm, 0.269 m,
  # 5 %); its 20 episodes a seed move the medians by a few millimetres. The rates weight 0.2 instead, seeds 1 / 2 / 3,
  # the same 100 episodes: crashes 5 / 0 / 0 %, success 94 / 95 / 98 %, but strict 40 / 25 / 12 %, 2.03 / 2.15 / 2.87
  # cm and 0.015 / 0.026 / 0.018 rad: fewer crashes for less precision, as the smoothness weight did.
  # Since 2026-12-21 (session 20) the actor's position error saturates at 0.25 m (from 0.5). Why: those agents
  # converged slowly near the pose (median error at 4 / 10 s: 3.0-5.3 / 1.6-1.9 cm on seeds 0, 1, 3, 4 and 4.9 /
  # 2.05 cm on seed 2, still falling 0.13-0.36 cm/s at the end); the saturated block's observation std was
  # 0.17-0.18 m, and at 0.25 m it is 0.08-0.10 m, so a centimetre is twice the normalised input (seed 2). On the
  # same 100 episodes, all five seeds: success 100 / 100 / 99 / 99 / 99 %, strict 50 / 76 / 58 / 90 / 84 %, crashes
  # 0 / 0 / 1 / 0 / 1 %, 1.69 / 1.35 / 1.47 / 1.04 / 1.16 cm, 0.011 / 0.008 / 0.011 / 0.008 / 0.007 rad: every seed
  # within 2 cm and 0.02 rad; the median error at 4 s 3.4 / 2.2 / 3.0 / 1.6 / 1.9 cm. About 11 minutes a run, two
  # sharing the cores. A narrower kernel instead (precision_scale 30, seed 2): 85 % success, strict 5 %, 3.6 cm,
  # 0.042 rad; not kept. Saturating at 0.125 m (seeds 0-2, the same 100 episodes): 100 % success each, strict 72 /
  # 83 / 83 %, 0.94 / 0.87 / 1.01 cm, 0.013 / 0.008 / 0.010 rad, but a median RMS error of 0.249 / 0.265 / 0.243 m
  # (0.234 / 0.227 / 0.244 at 0.25 m; on the README's 20 episodes 0.330 / 0.347 / 0.289 m against 0.28-0.31): the
  # actor then acts from 12.5 cm on as if it were 12.5 cm off, so the approach slows; not kept (seeds 3 and 4 not run).
  <<: *precise_hover
  n_timesteps: 4500000
  curriculum: {start: 0.1, until: 0.25, final: 0.1, final_from: 0.89, final_learning_rate: 0.0001}
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0, activation_fn: tanh, actor_hidden: [position_error]}
  checkpoint_freq: 500000
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0, tilt: 0.2, rates: 0.1}
    integral_observation: true
    position_error_limit: 0.25
rwvtol/Hexacopter-Track-v1: &precise_track
  # The precise hover recipe on the tracking tasks, with the position-error integral in the observation and a
  # 128-128 net over 5M steps. The plain recipe (the helicopter's, below) left one to three of five seeds per
  # env holding a position or attitude offset (Hexacopter-Track strict success 0 %, 4.6 cm; TiltQuad-Track
  # 67 % success, some seeds ignoring the attitude reference). With this one every seed of both envs succeeds
  # in all 20 evaluation episodes (seeds 10000..): Hexacopter-Track strict 85-100 %, final 0.9-1.4 cm, RMS
  # 0.060-0.095 m; TiltQuad-Track strict 100 %, final 0.4-0.7 cm, RMS 0.030-0.037 m; held-out success reached
  # 100 % from ~1.5M steps and select_best shipped snapshots from 2.25M-4.5M. About 15 minutes a run at
  # ~5,600 env-steps/s with two runs sharing the 2 cores (25-31 minutes beside a test run or two more trainings).
  <<: *precise_hover
  n_timesteps: 5000000
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0, activation_fn: tanh}
  checkpoint_freq: 500000
  eval_freq: 250000
  env_kwargs:
    reward_weights: {precision: 0.5, precision_scale: 10.0, attitude: 1.0}
    integral_observation: true
rwvtol/TiltQuad-Track-v0: *precise_track
rwvtol/Helicopter-Track-v0:
  # The defaults with a 128-128 net over 5M steps, the position-error integral in the observation and the best
  # snapshot on held-out episodes. Without the last two (until 2026-12-20) seeds 2 and 3 held an 11 cm offset
  # (0 % success in the 20 evaluation episodes, seeds 10000..); with them both fly all 20 (RMS 0.083 / 0.090 m,
  # final 4.5 / 4.3 cm), their held-out success 100 % from 2.75M / 1.5M steps. The precise recipe above was
  # tried on the same two seeds: held-out success (16 episodes, every 250k steps) peaked at 62.5 % (seed 2) and
  # 100 % (seed 3, 4.6 cm, strict 0 %) at 2.25-2.5M, then fell to 0 % from 3.25M on, both seeds holding a 25 cm
  # offset at 5M, as the helicopter hover degraded with the curriculum (above); its selected snapshots flew 45 %
  # and 100 % of the evaluation episodes, RMS 0.141 and 0.159 m: not kept. About 11.5 minutes a run at
  # ~7,400 env-steps/s with two sharing the machine (21-26 minutes with four).
  n_timesteps: 5000000
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.5, activation_fn: tanh}
  select_best: {episodes: 16}
  eval_freq: 250000
  env_kwargs: {integral_observation: true}
