"""``GET /`` and ``/dashboard``: a static page over the JSON API (no build step), and its
scripts and style sheet under ``/dashboard/assets/`` (same origin, nothing from elsewhere)."""

from __future__ import annotations

from importlib.resources import files

from fastapi import APIRouter
from fastapi.responses import HTMLResponse, Response

from app.api.errors import NotFound

router = APIRouter(tags=["dashboard"], include_in_schema=False)

ASSETS: dict[str, str] = {
    "dashboard.css": "text/css; charset=utf-8",
    "core.js": "text/javascript; charset=utf-8",
    "pictures.js": "text/javascript; charset=utf-8",
    "charts.js": "text/javascript; charset=utf-8",
    "job.js": "text/javascript; charset=utf-8",
    "pages.js": "text/javascript; charset=utf-8",
}
"""The files the page loads, by name: a fixed list, so no request names another file."""


def _static(name: str) -> str:
    return files("app").joinpath(f"static/{name}").read_text(encoding="utf-8")


@router.get("/", response_class=HTMLResponse)
@router.get("/dashboard", response_class=HTMLResponse)
async def dashboard() -> HTMLResponse:
    # The page holds no data: it calls the API with the key the person types in.
    return HTMLResponse(_static("dashboard.html"), headers={"Cache-Control": "no-cache"})


@router.get("/dashboard/assets/{name}")
async def asset(name: str) -> Response:
    media_type = ASSETS.get(name)
    if media_type is None:
        raise NotFound(f"no dashboard file '{name}'")
    return Response(_static(name), media_type=media_type, headers={"Cache-Control": "no-cache"})
