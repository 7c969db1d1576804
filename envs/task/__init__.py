"""The footstep task: the gait clock (``gait``), the built-in and planned footstep plans (``footsteps``,
``planner``, ``plans``, ``plan_generation``), how episodes are drawn (``episodes``), the push curriculum
(``curriculum``) and what the task reads of the simulation and when an episode ends (``state``). numpy and
mujoco only."""
