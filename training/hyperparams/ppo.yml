# PPO hyperparameters per env id, in rl-zoo3's layout: the special keys n_envs, n_timesteps,
# policy, normalize (true, false or VecNormalize keyword arguments), env_kwargs and policy_kwargs
# (a mapping; activation_fn by name: tanh, relu, elu, leaky_relu); every other key is a keyword
# argument of stable_baselines3.PPO. "lin_<value>" is a schedule decaying linearly to 0.
# Unlike rl-zoo3, nothing here is evaluated as Python.
SegmentedFootStand-v0: &standing
  n_envs: 2
  n_timesteps: !!float 1e6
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

FlatFootStand-v0: *standing

LIPStand-v0:
  <<: *standing
  n_timesteps: !!float 3e5
