# The fast recipe with the disturbances a real robot meets (issue #29): action latency, harder pushes from any
# direction, low and high friction, heavier and lighter links, and a wider start pose. Only what changes is here;
# the rest is fast.yaml.
base: fast
env:
  domain_rand:
    action_latency: [0, 20]  # physics steps (ms), drawn per episode: the new target reaches the servos that late
    push_force: 200.0        # N for 0.2 s at a random time and direction: impulses of up to 40 N·s (fast: 8)
    friction: [0.3, 1.5]     # fast: 0.6-1.2
    mass_scale: [0.9, 1.1]   # link mass and inertia, fast: 0.95-1.05
    # rad, uniform per leg joint (fast and every evaluation: 0.05). Holding the nominal pose (zero action) from
    # 0.05 falls in 1 % of starts, from 0.075 in 13 %: training meets the hard starts that often, so that a
    # start at 0.05 is no longer rare for the policy (the shipped fast policies fell in 5.7-11.5 % of them)
    init_joint_noise: 0.075
