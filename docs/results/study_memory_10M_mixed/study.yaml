task: jvrc_mixed
policies:
- mamba_memory
- lstm
- gru
- mamba
- mlp
seeds:
- 0
budget_samples: 10000000
preset: memory
overrides: {}
