"""What the robot already knows: an observation given next to the task text.

Three shapes are accepted: plain text (read together with the task), facts in the extraction
format (``{"objects": [...], "init": [...]}``), or a scene graph (DELTA's rooms → items), which
the domain's ``scene_graph`` section maps to facts. Structured facts go straight into ``init``
without any LLM.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

from app.planning import DomainSpec, Extraction, TaskSource, is_scene_graph, scene_graph_facts
from app.planning.model import ExtractionFormatError


@dataclass(frozen=True)
class Observation:
    facts: Extraction | None = None
    """Everything the observation states (for a scene graph: every item, unpruned)."""
    text: str | None = None
    kind: str = "none"
    """none | text | facts | scene_graph"""
    graph: Mapping[str, Any] | None = None
    graph_spec: Mapping[str, Any] | None = None

    def facts_for_goal(self, goal_objects: Collection[str]) -> Extraction | None:
        """The facts to plan with: a scene graph is pruned to the items the goal is about
        (whole-house graphs make optimal planning far slower without changing the plan)."""
        if self.graph is None or self.graph_spec is None or not goal_objects:
            return self.facts
        return scene_graph_facts(self.graph_spec, self.graph, relevant=goal_objects)


def task_source(task: str, observation: Observation) -> TaskSource:
    """What an extraction of ``task`` must be grounded in: its text, the observation's text and
    the objects a structured observation states."""
    text = task if not observation.text else f"{task}\n{observation.text}"
    facts = observation.facts
    return TaskSource(text, frozenset(o.name for o in facts.objects) if facts else frozenset())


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
    if is_scene_graph(observation):
        if spec.scene_graph is None:
            raise ExtractionFormatError(
                f"domain '{spec.id}' has no scene_graph mapping; send the observation as "
                "extraction-format facts or as text"
            )
        return Observation(facts=scene_graph_facts(spec.scene_graph, observation),
                           kind="scene_graph", graph=observation, graph_spec=spec.scene_graph)
    raise ExtractionFormatError(
        "the observation must be text, facts in the extraction format "
        "({\"objects\": [...], \"init\": [...]}), or a scene graph"
    )


def _goal_objects(raw: Any) -> set[str]:
    if isinstance(raw, Extraction):
        return {a for fact in raw.goal for a in fact.args}
    goal = raw.get("goal") if isinstance(raw, Mapping) else None
    names: set[str] = set()
    for fact in goal if isinstance(goal, list) else []:
        args = fact.get("args") if isinstance(fact, Mapping) else None
        names.update(str(a) for a in (args if isinstance(args, list) else []))
    return names


def with_observation(raw: Any, observation: Observation) -> Any:
    """Prepend what the observation already states to an extraction (raw JSON or
    ``Extraction``): its objects and initial facts, pruned to the goal for scene graphs."""
    known = observation.facts_for_goal(_goal_objects(raw))
    if known is None:
        return raw
    if isinstance(raw, Extraction):
        return known.merged(raw)
    if isinstance(raw, Mapping):
        merged = dict(raw)
        base = known.to_json()
        for key in ("objects", "init"):
            items = raw.get(key)
            merged[key] = base[key] + (items if isinstance(items, list) else [])
        merged.setdefault("goal", [])
        return merged
    return raw
