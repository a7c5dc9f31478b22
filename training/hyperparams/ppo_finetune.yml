# PPO fine-tuning of a distilled student (`bobgym train --algo ppo --init-from RUN_DIR
# --hyperparams training/hyperparams/ppo_finetune.yml`, issue 18). The standing PPO settings
# (ppo.yml) with the action noise cut to the student's own error (exp(-3.5) = 0.03 in normalised
# units: ppo.yml's exp(-1) = 0.37 tips the flat foot at almost every step) and a smaller step
# size, and the actor frozen for the first 30k steps while the critic learns the student's values
# (from a random critic, PPO's first updates undid the imitation).
FlatFootStand-v0: &finetune
  n_envs: 2
  n_timesteps: !!float 3e5
  critic_warmup: 30000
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
  <<: *finetune
