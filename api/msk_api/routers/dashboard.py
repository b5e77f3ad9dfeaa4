"""The dashboard: ``/`` serves web/msk_web/static/index.html, ``/static`` its files."""

from __future__ import annotations

from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

from msk_web import STATIC_DIR

router = APIRouter(include_in_schema=False)
INDEX = STATIC_DIR / "index.html"


@router.get("/", response_model=None)
def dashboard() -> FileResponse | HTMLResponse:
    if INDEX.exists():
        return FileResponse(INDEX, headers={"Cache-Control": "no-cache"})
    return HTMLResponse("<p>msk-opt API: see <a href='/docs'>/docs</a></p>")


def mount_static(app: FastAPI) -> None:
    """Serve the dashboard's files under ``/static`` (when they are installed)."""
    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
