# TD3 — same schedule as sac.yml; `action_noise: <sigma>` becomes NormalActionNoise(0, sigma).
PreslidingAxis-v0: &td3_residual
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
  learning_rate: 1.0e-3
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  action_noise: 0.1
  policy_kwargs:
    net_arch: [64, 64]

PreslidingAxisFFFO-v0:
  <<: *td3_residual
