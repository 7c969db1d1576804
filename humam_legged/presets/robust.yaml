# The fast recipe with the disturbances a real robot meets (issue #29): action latency, low and high friction,
# heavier and lighter links and a wider start pose; the shipped policies are the fast ones fine-tuned under it.
# Only what changes is here; the rest is fast.yaml.
#
# The pushes stay fast's (40 N for 0.2 s: <= 8 N·s). Pushes of up to 40 N·s in training (push_force: 200) cost
# the gait: the step reward's reach fell from 0.99 to 0.72 of the forward targets and reward per step by 10-13 %
# forward and curved, the push curriculum included, where latency and the start pose cost <= 3 %
# (docs/results/mamba_fast_onefactor_mixed). The earlier robust runs added `--set env.domain_rand.push_force=200`.
base: fast
env:
  domain_rand:
    action_latency: [0, 20]  # physics steps (ms), drawn per episode: the new target reaches the servos that late
    friction: [0.3, 1.5]     # fast: 0.6-1.2
    mass_scale: [0.9, 1.1]   # link mass and inertia, fast: 0.95-1.05
    # rad, uniform per leg joint (fast and every evaluation: 0.05). Holding the nominal pose (zero action) from
    # 0.05 falls in 1 % of starts, from 0.075 in 13 %: training meets the hard starts that often, so that a
    # start at 0.05 is no longer rare for the policy (the fast policies fell in 5.7-11.5 % of them)
    init_joint_noise: 0.075
