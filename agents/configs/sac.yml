# SAC hyperparameters per env id (RL Zoo style).  Run settings (used by agents/train.py):
#   n_timesteps, n_envs (native vector env), normalize (VecNormalize on observations),
#   max_episode_steps, env_kwargs, eval_freq / checkpoint_freq (env steps).
# Every other key goes to the SB3 constructor.  Override with `--hyperparams key=value`.
PreslidingAxis-v0: &sac_residual
  n_timesteps: 300000
  n_envs: 4
  normalize: true
  max_episode_steps: 2000
  env_kwargs:
    randomize: mild
    max_distance_mm: 200.0
    hold_s: 0.25
  eval_freq: 20000
  checkpoint_freq: 20000
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]

PreslidingAxisFFFO-v0:
  <<: *sac_residual
