# SAC hyperparameters per env id, in rl-zoo3's layout (see ppo.yml for the special keys).
# The replay buffer is saved with every checkpoint (for --resume): keep buffer_size modest.
SegmentedFootStand-v0: &standing
  n_envs: 1
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_starts: 10000
  buffer_size: 200000
  batch_size: 256
  learning_rate: !!float 3e-4
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch: [256, 256]

FlatFootStand-v0: *standing

LIPStand-v0:
  <<: *standing
  n_timesteps: !!float 1e5
