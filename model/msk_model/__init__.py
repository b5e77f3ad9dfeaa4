"""The Anderson & Pandy (1999) 3D musculoskeletal jumping model, in MuJoCo."""

from msk_model.model import JumpModel, ModelError, load_model
from msk_model.options import ModelOptions

__all__ = ["JumpModel", "ModelError", "ModelOptions", "load_model"]
