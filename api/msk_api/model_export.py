"""``GET /model/export?format=osim|mjcf``: the default model for OpenSim or MuJoCo alone."""

from __future__ import annotations

from functools import cache
from typing import Annotated

from fastapi import APIRouter, Query
from fastapi.responses import Response

from msk_model import load_model
from msk_model.export import ExportFormat, export_model

router = APIRouter(tags=["service"])


@cache
def _export(fmt: ExportFormat) -> str:
    """The export of the paper's model (made once per process: the squat takes seconds)."""
    return export_model(load_model(), fmt)


@router.get("/model/export", response_class=Response, responses={
    200: {"content": {"application/xml": {}},
          "description": "an OpenSim 4 model (.osim) or a standalone MJCF, posed in the "
                         "initial squat (docs/decisions/0027-model-export.md)"}})
def model_export(fmt: Annotated[ExportFormat, Query(
        alias="format",
        description="osim: OpenSim 4 model; mjcf: MuJoCo model without the compiled core")]
        ) -> Response:
    """The paper's model as a file to download."""
    name = f"anderson_pandy_1999{fmt.suffix}"
    return Response(_export(fmt), media_type="application/xml",
                    headers={"Content-Disposition": f'attachment; filename="{name}"'})
