# rl-zoo3's copy of ../sac.yml, written by `python -m bobgym.training.zoo`: do not edit.
# python -m rl_zoo3.train --algo sac --env ENV_ID --gym-packages bobgym -conf THIS_FILE
SegmentedFootStand-v0:
  n_envs: 1
  n_timesteps: 500000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_starts: 10000
  buffer_size: 200000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[256, 256])
FlatFootStand-v0:
  n_envs: 1
  n_timesteps: 500000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_starts: 10000
  buffer_size: 200000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[256, 256])
LIPStand-v0:
  n_envs: 1
  n_timesteps: 100000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
  learning_starts: 10000
  buffer_size: 200000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[256, 256])
