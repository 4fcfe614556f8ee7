"""What the robot already knows: an observation given next to the task text.

Three shapes are accepted: plain text (read together with the task), facts in the extraction
format (``{"objects": [...], "init": [...]}``), or a scene graph (DELTA's rooms → items), which
the domain's ``scene_graph`` section maps to facts. Structured facts go straight into ``init``
without any LLM.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from app.planning.domain_spec import DomainSpec
from app.planning.errors import ExtractionFormatError
from app.planning.extraction import Extraction


@dataclass(frozen=True)
class Observation:
    facts: Extraction | None = None
    text: str | None = None
    kind: str = "none"
    """none | text | facts | scene_graph"""


def read_observation(spec: DomainSpec, observation: Any) -> Observation:
    """Turn a client's observation into known facts and/or text. Raises ``PlanningError``."""
    if observation is None or observation == "" or observation == {}:
        return Observation()
    if isinstance(observation, str):
        return Observation(text=observation, kind="text")
    if isinstance(observation, Mapping) and ("objects" in observation or "init" in observation):
        facts = Extraction.from_json(
            {"objects": observation.get("objects", []), "init": observation.get("init", [])}
        )
        return Observation(facts=facts, kind="facts")
    from app.planning.scene_graph import is_scene_graph, scene_graph_facts

    if is_scene_graph(observation):
        if spec.scene_graph is None:
            raise ExtractionFormatError(
                f"domain '{spec.id}' has no scene_graph mapping; send the observation as "
                "extraction-format facts or as text"
            )
        return Observation(facts=scene_graph_facts(spec.scene_graph, observation),
                           kind="scene_graph")
    raise ExtractionFormatError(
        "the observation must be text, facts in the extraction format "
        "({\"objects\": [...], \"init\": [...]}), or a scene graph"
    )
