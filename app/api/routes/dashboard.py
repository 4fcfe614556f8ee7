"""``GET /`` and ``/dashboard``: a single static page over the JSON API (no build step)."""

from __future__ import annotations

from importlib.resources import files

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

router = APIRouter(tags=["dashboard"], include_in_schema=False)


def _page() -> str:
    return files("app").joinpath("static/dashboard.html").read_text(encoding="utf-8")


@router.get("/", response_class=HTMLResponse)
@router.get("/dashboard", response_class=HTMLResponse)
async def dashboard() -> HTMLResponse:
    # The page holds no data: it calls the API with the key the person types in.
    return HTMLResponse(_page(), headers={"Cache-Control": "no-cache"})
