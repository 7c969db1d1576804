task: jvrc_mixed
policies:
- mamba
seeds:
- 0
budget_samples: 3000000
preset: paper
overrides:
  algorithm.value_loss_coef: 0.0025
