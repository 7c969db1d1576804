task: jvrc_mixed
policies:
- mamba
- mlp
seeds:
- 0
- 1
budget_samples: 10000000
preset: fast_paper_arch
overrides: {}
