"""Barrett WAM + BarrettHand robot models: dimensions (:mod:`.barrett`), the SDF generator
(:mod:`.generate_models`) and pydrake helpers (:mod:`.drake_helpers`)."""

from .barrett import SENSORS, TactileSensor, model_path, models_dir, wam_forward_kinematics

__all__ = ["SENSORS", "TactileSensor", "model_path", "models_dir", "wam_forward_kinematics"]
