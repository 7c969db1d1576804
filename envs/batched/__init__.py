"""The batched env: ``step_env.StepEnv`` (rsl-rl's ``VecEnv`` over MuJoCo's batched rollouts), its action
pipeline (``control``) and its episode statistics (``episode_stats``). The only part of ``envs`` that imports
torch and rsl-rl."""
