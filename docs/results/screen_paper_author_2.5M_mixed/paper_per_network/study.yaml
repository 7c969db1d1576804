task: jvrc_mixed
policies:
- mamba
seeds:
- 0
budget_samples: 2500000
preset: paper
overrides:
  algorithm.optimizers: per_network
