task: jvrc_mixed
policies:
- mamba
- mlp
seeds:
- 0
- 1
- 2
budget_samples: 20000000
preset: paper_author
overrides: {}
