# PPO in RL Zoo's format (see sac.yml), many envs of the native vector env.
PreslidingAxis-v0: &ppo_residual
  n_timesteps: 300000
  n_envs: 64
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    randomize: mild
    max_distance_mm: 200.0
    hold_s: 0.25
  policy: MlpPolicy
  learning_rate: 3.0e-4
  n_steps: 128
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0

PreslidingAxisFFFO-v0:
  <<: *ppo_residual

agents_run_settings:  # python -m agents train only (RL Zoo reads just the env entries)
  eval_freq: 20000
  checkpoint_freq: 20000
  keep_checkpoints: 3
