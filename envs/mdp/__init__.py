"""What the policy sees and is paid: the observation layout built from a robot's spec (``observations``) and the
reward terms (``rewards``). numpy only."""
