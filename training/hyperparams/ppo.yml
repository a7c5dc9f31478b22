# PPO hyperparameters per env id, in rl-zoo3's layout: the special keys n_envs, n_timesteps,
# policy, normalize (true, false or VecNormalize keyword arguments), env_kwargs and policy_kwargs
# (a mapping; activation_fn by name: tanh, relu, elu, leaky_relu); every other key is a keyword
# argument of stable_baselines3.PPO. "lin_<value>" is a schedule decaying linearly to 0.
# Unlike rl-zoo3, nothing here is evaluated as Python.
SegmentedFootStand-v0: &standing
  n_envs: 2
  n_timesteps: !!float 2e6  # the shipped agent's budget (1e6 covered more, resisted less)
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    log_std_init: -1.0
    ortho_init: true
    activation_fn: tanh
    net_arch: {pi: [128, 128], vf: [128, 128]}

FlatFootStand-v0:
  <<: *standing
  n_timesteps: !!float 1e6

LIPStand-v0:
  <<: *standing
  n_timesteps: !!float 3e5

# bLIPM (issue 6): the standing settings; 2-D action, 8-D observation, 10 ms env steps. The
# env's default speed cost (1.0) makes staying up after a large push score below falling
# (1 - (v - v*)^2 < 0 once |v - v*| > 1 m/s, and a 150 % bw, 100 ms push adds 1.47 m/s), so
# the cost is cut to 0.25 (break-even at 2 m/s). The step budgets fit ~12 min on 2 cores.
BLIPMStand-v0: &blipm
  <<: *standing
  n_timesteps: !!float 7e5
  gamma: 0.995
  env_kwargs: {speed_cost_weight: 0.25}

BLIPMWalk-v0:
  <<: *blipm
  n_timesteps: !!float 6e5
