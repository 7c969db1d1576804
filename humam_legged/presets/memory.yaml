# Issue #44's comparison of the memory policies (mamba_memory, lstm, gru) with mamba and mlp, where memory should
# matter: robust's randomization (latency 0-20 ms, friction 0.3-1.5, masses +-10 %, the wider start pose) with pushes
# of up to 40 N·s in training, under the push curriculum (the ceiling starts at fast's 8 N·s and rises as the policy
# survives its pushes). Of the two ways to train big pushes measured one factor at a time
# (docs/results/mamba_fast_onefactor_mixed), the curriculum cost forward and curved walking least (reward per step
# -4 / -6 % against -13 / -10 % for the full pushes from the start). Only what changes is here; the rest is robust's.
base: robust
env:
  domain_rand:
    push_force: 200  # N over 0.2 s: at most 40 N·s
    push_curriculum:
      enabled: true
