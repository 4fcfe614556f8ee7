"""The HTTP API's routers, one module per resource: each parses a request, calls the service
(app.pipeline, app.db.repo) and presents the answer (app.api.views) as its ``response_model``."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.routes import dashboard, domains, health, jobs, plans, solve

ROUTERS: tuple[APIRouter, ...] = (plans.router, jobs.router, solve.router, domains.router,
                                  health.router, dashboard.router)
"""In the order the app includes them (the OpenAPI document lists them so)."""
