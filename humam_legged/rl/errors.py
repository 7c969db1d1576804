"""``TrainingError``: a user error in a command line (a bad run, checkpoint or ``--set`` value).

Its own module, free of torch, so that the torch-free deploy loop (``scripts/play.py --onnx``) can catch it on a
machine without torch.
"""


class TrainingError(Exception):
    """A user error in the training command line (bad run, checkpoint or ``--set`` value)."""
