"""The robot as data and as a compiled model: its spec (``spec``), the MJCF's compilation and mass (``model``), the
adapter that runs another description of it (``adapter``) and the per-env randomization of its model
(``randomization``). numpy, yaml and mujoco only."""
