task: jvrc_mixed
policies:
- mamba
seeds:
- 0
budget_samples: 2500000
preset: paper_author
overrides:
  algorithm.schedule_iterations: 4167
  algorithm.normalize_value: true
