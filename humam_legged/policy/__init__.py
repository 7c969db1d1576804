"""A trained policy as a deliverable: its metadata, its ONNX export, the torch-free deploy loop and replays.

Modules: ``metadata`` (loading runs, the ONNX metadata and the env it restores), ``export`` (the deterministic
export module and ONNX), ``deploy`` (numpy, mujoco and onnxruntime only), ``replay`` (video, traces, plots),
``play`` (the replay of one policy, ``scripts/play.py``).
"""
