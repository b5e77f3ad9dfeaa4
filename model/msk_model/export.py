"""Export the model for the field's own tools: an OpenSim 4 model or a standalone MJCF.

``export_model(model, "osim")`` and ``export_model(model, "mjcf")`` return the file's text;
both start from the static initial squat (OpenSim's default coordinate values and muscle
activations, MuJoCo's keyframe ``squat``). docs/decisions/0027-model-export.md says what
each one matches.
"""

from __future__ import annotations

from enum import StrEnum

from msk_model.export_mjcf import mjcf_xml
from msk_model.export_osim import osim_xml
from msk_model.model import JumpModel, ModelError
from msk_model.posture import equilibrium


class ExportFormat(StrEnum):
    """The formats ``export_model`` writes."""

    OSIM = "osim"
    MJCF = "mjcf"

    @property
    def suffix(self) -> str:
        """The usual file suffix: ``.osim`` or ``.xml``."""
        return ".osim" if self is ExportFormat.OSIM else ".xml"


def export_format(name: str) -> ExportFormat:
    """The format called ``name``; a ``ModelError`` naming the choices otherwise."""
    try:
        return ExportFormat(name)
    except ValueError:
        choices = ", ".join(f.value for f in ExportFormat)
        raise ModelError(f"format must be one of {choices}; got {name!r}") from None


def export_model(model: JumpModel, fmt: ExportFormat | str) -> str:
    """The text of ``model`` in format ``fmt``, posed in its initial squat."""
    fmt = export_format(str(fmt))
    eq = equilibrium(model)
    if fmt is ExportFormat.OSIM:
        return osim_xml(model, default_qpos=eq.qpos, default_activations=eq.activations)
    return mjcf_xml(model, squat_qpos=eq.qpos, squat_activations=eq.activations)
