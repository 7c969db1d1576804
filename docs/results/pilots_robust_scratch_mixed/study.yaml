task: jvrc_mixed
policies:
- mamba
- mlp
seeds:
- 0
budget_samples: 20000000
preset: robust
overrides:
  env.domain_rand.push_force: 200.0
