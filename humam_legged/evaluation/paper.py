"""The HuMam paper's published figures, for side-by-side tables (Tables 3 to 6 of the paper).

Each entry is (HuMam, baseline MLP). Rewards are mean weighted reward per control step (Table 4), energy per
task is J/m, W and W/kg (Table 6; standing has no distance), learning figures are env samples and training
returns (Table 3).
"""

from __future__ import annotations

POLICIES: dict[str, str] = {"mamba": "Mamba", "mlp": "MLP"}
"""Our names of the paper's two policies (HuMam, then its MLP baseline: the order of every pair below) and how
the report labels them."""

REWARD_TERMS: dict[str, dict[str, tuple[float, float]]] = {  # Table 4: task -> term -> (HuMam, baseline)
    "jvrc_standing": {
        "foot_force": (0.131, 0.102), "foot_velocity": (0.143, 0.134), "step": (0.423, 0.413),
        "orientation": (0.049, 0.048), "height": (0.041, 0.039), "upper_body": (0.049, 0.048), "total": (0.837, 0.785),
    },
    "jvrc_lateral": {
        "foot_force": (0.133, 0.133), "foot_velocity": (0.124, 0.123), "step": (0.351, 0.351),
        "orientation": (0.049, 0.047), "height": (0.045, 0.043), "upper_body": (0.049, 0.048), "total": (0.752, 0.746),
    },
    "jvrc_curved": {
        "foot_force": (0.132, 0.136), "foot_velocity": (0.125, 0.122), "step": (0.279, 0.284),
        "orientation": (0.042, 0.044), "height": (0.044, 0.042), "upper_body": (0.049, 0.048), "total": (0.672, 0.677),
    },
    "jvrc_forward": {
        "foot_force": (0.132, 0.139), "foot_velocity": (0.128, 0.121), "step": (0.270, 0.299),
        "orientation": (0.049, 0.047), "height": (0.041, 0.041), "upper_body": (0.049, 0.047), "total": (0.668, 0.694),
    },
    "jvrc_backward": {
        "foot_force": (0.131, 0.129), "foot_velocity": (0.127, 0.121), "step": (0.352, 0.349),
        "orientation": (0.049, 0.048), "height": (0.046, 0.044), "upper_body": (0.049, 0.049), "total": (0.754, 0.740),
    },
}  # fmt: skip
REWARD_MEAN = (0.737, 0.728)  # Table 4, average over the five tasks

ENERGY: dict[str, dict[str, tuple[float, float]]] = {  # Table 6: task -> metric -> (HuMam, baseline)
    "jvrc_standing": {"power_w": (35.08, 57.48), "power_w_per_kg": (0.56, 0.92)},
    "jvrc_lateral": {"j_per_m": (963, 1395), "power_w": (95.45, 121.10), "power_w_per_kg": (1.53, 1.94)},
    "jvrc_curved": {"j_per_m": (1303, 1055), "power_w": (95.17, 131.93), "power_w_per_kg": (1.53, 2.11)},
    "jvrc_forward": {"j_per_m": (421, 673), "power_w": (107.59, 183.32), "power_w_per_kg": (1.72, 2.94)},
    "jvrc_backward": {"j_per_m": (853, 952), "power_w": (97.47, 105.46), "power_w_per_kg": (1.56, 1.69)},
}
ENERGY_MEAN = {"j_per_m": (885, 1019), "power_w": (86.15, 119.86), "power_w_per_kg": (1.38, 1.92)}  # J/m: walking

TORQUE_FORWARD_MEAN_CHANGE = -9.6  # Table 5: HuMam's mean absolute joint torque against the MLP's, forward (%)

LEARNING = {  # Table 3: metric -> (HuMam, baseline); samples in env steps
    "samples_to_240": (15.8e6, 18.2e6),
    "samples_to_260": (20.2e6, 35.0e6),
    "curve_deviation": (7.81, 12.08),
    "late_variance": (39.87, 102.10),
    "peak": (285.50, 269.85),
    "final": (277.50, 263.03),  # mean over the last 10 % of training
}


def implied_speed(task: str) -> tuple[float, float] | None:
    """Walking speed (m/s) the paper's Table 6 implies, average power over energy per metre (None for standing)."""
    energy = ENERGY[task]
    if "j_per_m" not in energy:
        return None
    return tuple(w / j for w, j in zip(energy["power_w"], energy["j_per_m"], strict=True))
