"""Structured observations read as facts: a scene graph mapped by its domain's ``scene_graph``
section (``scene_graph``)."""

from app.planning.observe.scene_graph import (
    SceneGraphError,
    SceneGraphSpec,
    is_scene_graph,
    parse_spec,
    scene_graph_facts,
    spec_predicates,
)

__all__ = [
    "SceneGraphError", "SceneGraphSpec", "is_scene_graph", "parse_spec", "scene_graph_facts",
    "spec_predicates",
]
