# PPO fine-tuning on the push protocol's harder trials (`bobgym train --algo ppo --init-from
# RUN_DIR --hyperparams training/hyperparams/ppo_finetune_protocol_hard.yml --push
# runs/flat.push.parquet`, issue 18): ppo_finetune_protocol.yml's settings with f uniform in
# [0.4, 1.3] instead of [0, 1.3], so that most trials are near the boundary (the shipped flat
# agent's last step, from the agent of ppo_finetune_protocol.yml).
FlatFootStand-v0: &protocol
  n_envs: 2
  n_timesteps: !!float 1e6
  critic_warmup: 30000
  protocol: {fractions: [0.4, 1.3], horizon_s: 3.0}
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}  # the student's statistics, frozen
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_5e-5
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    log_std_init: -3.5
    ortho_init: true
    activation_fn: tanh
    net_arch: {pi: [128, 128], vf: [128, 128]}

SegmentedFootStand-v0:
  <<: *protocol
