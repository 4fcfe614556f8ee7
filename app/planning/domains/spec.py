"""A domain as the service knows it: PDDL model, glossary, planner config, worked example.

``load_domain`` reads the two texts (``domain.pddl`` and ``domain.yaml``) and checks they agree;
``load_domain_dir`` reads one folder of ``domains/``. Deeper checks that need the planner (the
example solves) live in ``app.planning.domains.library``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from app.planning.domains.glossary import Glossary, GlossaryError, parse_glossary, template_slots
from app.planning.domains.yaml_text import load_yaml
from app.planning.downward.configs import CONFIGS, DEFAULT_PORTFOLIO, PORTFOLIOS
from app.planning.model.errors import ExtractionFormatError, PDDLParseError
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import DomainModel, parse_domain
from app.planning.model.quality import PlanQuality
from app.planning.observe.scene_graph import SceneGraphError, parse_spec, spec_predicates

DOMAIN_ID = re.compile(r"^[a-z][a-z0-9_-]{0,63}$")
DEFAULT_CONFIG = "lama-first"
MAX_YAML_CHARS = 500_000


class DomainSpecError(GlossaryError):
    """A domain's texts are malformed or disagree with each other."""

    code = "invalid_domain"


@dataclass(frozen=True)
class DomainSpec:
    """One domain as the service uses it: the parsed PDDL model, the glossary the extractors and
    the plain-words lines read, the planner config, and the worked example the prompts show."""

    id: str
    title: str
    description: str
    planner_config: str
    model: DomainModel
    glossary: Glossary
    example_task: str
    example_extraction: Extraction
    scene_graph: Mapping[str, Any] | None = None
    aliases: tuple[str, ...] = ()
    """Other names the domain is known by (a benchmark suite's folder or PDDL name)."""
    replan_portfolio: str | None = DEFAULT_PORTFOLIO
    """The portfolio the slow system re-plans a timed-out problem with (``planner.portfolio``);
    None: its own config again (the default for a domain whose config is not lama-first)."""
    quality: PlanQuality | None = None
    """``planner.quality``: the domain's default for a job's plan quality (None: the server's)."""
    quality_budget_s: float | None = None
    """``planner.quality_budget_s``: the domain's default improvement budget (None: the server's)."""
    pddl_text: str = field(default="", repr=False)
    yaml_text: str = field(default="", repr=False)

    @property
    def has_example(self) -> bool:
        """Tell whether the domain has a worked example (a drafted one may have none: its
        prompts are then zero-shot, and nothing is learned from an example)."""
        return bool(self.example_task)


def _quality(planner: Mapping[str, Any]) -> tuple[PlanQuality | None, float | None]:
    """``planner.quality`` and ``planner.quality_budget_s``, each None when left out."""
    quality = planner.get("quality")
    if quality is not None and quality not in set(PlanQuality):
        raise DomainSpecError(f"domain.yaml: planner.quality {quality!r} is not one of "
                              f"{', '.join(PlanQuality)}")
    budget = planner.get("quality_budget_s")
    if budget is not None and (isinstance(budget, bool) or not isinstance(budget, int | float)
                               or not 0 < budget <= 3600):
        raise DomainSpecError("domain.yaml: planner.quality_budget_s must be a number of "
                              "seconds, above 0 and at most 3600")
    return (None if quality is None else PlanQuality(quality),
            None if budget is None else float(budget))


def _require_str(data: Mapping[str, Any], key: str, value: Any = None) -> str:
    value = data.get(key) if value is None else value
    if not isinstance(value, str) or not value.strip():
        raise DomainSpecError(f"domain.yaml: '{key}' must be a non-empty string")
    return value.strip()


# Parameter names that read as the word introducing their slot ("drive {0} from {1}").
_SLOT_WORDS = frozenset({"from", "to", "at", "in", "on", "into", "onto", "by", "via", "with"})


def _template_fix(template: str, missing: list[int], names: tuple[str, ...]) -> str:
    """The template with the slots it lacks added at its end: a suggestion that loads."""
    added = []
    for i in missing:
        word = names[i].lstrip("?").lower() if i < len(names) else ""
        added.append(f"{word if word in _SLOT_WORDS else 'with'} {{{i}}}")
    return f"{template.rstrip()} {' and '.join(added)}"


def _check_templates(name: str, arity: int, templates: tuple[str, ...], where: str,
                     names: tuple[str, ...] = ()) -> None:
    for template in templates:
        slots = template_slots(template)
        if sorted(slots) == list(range(arity)):
            continue
        # Say which argument is wrong and how, and suggest a template that would load.
        def label(i: int) -> str:
            return f"{{{i}}} ({names[i]})" if i < len(names) else f"{{{i}}}"

        missing = [i for i in range(arity) if i not in slots]
        twice = sorted({i for i in slots if slots.count(i) > 1})
        beyond = sorted({i for i in slots if i >= arity})
        problems = []
        if missing:
            problems.append("does not name " + ", ".join(label(i) for i in missing))
        if twice:
            problems.append("names " + ", ".join(label(i) for i in twice) + " more than once")
        if beyond:
            problems.append("names " + ", ".join(f"{{{i}}}" for i in beyond)
                            + f" but there are only {arity} argument(s)")
        wanted = (f"each of its {arity} argument(s) {{0}}..{{{arity - 1}}} exactly once"
                  if arity else "no argument (it has none)")
        fix = (f"; add it, e.g. {_template_fix(template, missing, names)!r}"
               if missing and not twice and not beyond else "")
        raise DomainSpecError(
            f"domain.yaml: {where} '{name}' template {template!r} {' and '.join(problems)}: "
            f"it must name {wanted}{fix}"
        )


def _check_glossary(model: DomainModel, glossary: Glossary) -> None:
    declared_types = set(model.types) - {"object"}
    _same_names("types", declared_types, set(glossary.types))
    _same_names("constants", set(model.constants), set(glossary.constants))
    _same_names("predicates", set(model.predicates), set(glossary.predicates))
    _same_names("actions", set(model.actions), set(glossary.actions))
    for name, gloss in glossary.predicates.items():
        arity = model.predicates[name].arity
        if not gloss.templates:
            raise DomainSpecError(f"domain.yaml: predicate '{name}' needs at least one template")
        names = model.predicates[name].arg_names
        _check_templates(name, arity, gloss.templates, "predicate", names)
        _check_templates(name, arity, gloss.negated_templates, "predicate", names)
        _check_templates(name, arity, gloss.count_templates, "predicate", names)
    _same_names("functions", set(model.function_sigs), set(glossary.functions))
    for name, fgloss in glossary.functions.items():
        fsig = model.function_sigs[name]
        if not fgloss.templates:
            raise DomainSpecError(f"domain.yaml: function '{name}' needs at least one template, "
                                  f"naming its arguments and its value {{{fsig.arity}}}")
        # The value is one more slot, after the arguments.
        _check_templates(name, fsig.arity + 1, fgloss.templates, "function",
                         (*fsig.arg_names, "value"))
    for name, action in glossary.actions.items():
        sig = model.actions[name]
        _check_templates(name, sig.arity, (action.template,), "action",
                         tuple(p for p, _ in sig.parameters))
    for default in glossary.defaults:
        unknown = sorted(set(default.unless) - set(model.predicates))
        if unknown:
            raise DomainSpecError(f"domain.yaml: default {default.states!r} names predicates the "
                                  f"PDDL does not declare: {', '.join(unknown)}")


def _same_names(section: str, in_pddl: set[str], in_yaml: set[str]) -> None:
    missing = sorted(in_pddl - in_yaml)
    extra = sorted(in_yaml - in_pddl)
    if missing:
        raise DomainSpecError(f"domain.yaml: {section} not glossed: {', '.join(missing)}")
    if extra:
        raise DomainSpecError(
            f"domain.yaml: {section} glossed but not in the PDDL: {', '.join(extra)}"
        )


def _check_scene_graph(model: DomainModel, section: Any) -> None:
    if not isinstance(section, Mapping):
        raise DomainSpecError("domain.yaml: 'scene_graph' must be a mapping")
    try:
        arities = spec_predicates(parse_spec(section))
    except SceneGraphError as exc:
        raise DomainSpecError(f"domain.yaml: scene_graph: {exc}") from exc
    for name, arity in sorted(arities.items()):
        sig = model.predicates.get(name)
        if sig is None or sig.arity != arity:
            raise DomainSpecError(
                f"domain.yaml: scene_graph uses predicate '{name}' with {arity} argument(s), "
                "which the PDDL does not declare so"
            )


def _example(data: Mapping[str, Any]) -> tuple[str, Extraction]:
    """The worked example's task and extraction; ("", empty) when the yaml has none."""
    example = data.get("example")
    if example is None:
        return "", Extraction()
    if not isinstance(example, Mapping):
        raise DomainSpecError("domain.yaml: 'example' must be a mapping with 'task' and "
                              "'extraction' (or leave it out: no worked example)")
    try:
        extraction = Extraction.from_json(example.get("extraction"))
    except ExtractionFormatError as exc:
        raise DomainSpecError(f"domain.yaml: example.extraction: {exc}") from exc
    return _require_str(example, "example.task", example.get("task")), extraction


def load_domain(pddl_text: str, yaml_text: str, *, expected_id: str | None = None) -> DomainSpec:
    """Read a domain from its two texts. Raises ``DomainSpecError`` or ``PDDLParseError``.

    ``expected_id``: the folder a built-in domain is read from; its id, and its PDDL's
    ``(domain NAME)``, must both be that. A registered domain's id may differ from its PDDL
    name (problems are written with the PDDL's name)."""
    if len(yaml_text) > MAX_YAML_CHARS:
        raise DomainSpecError(f"domain.yaml is larger than {MAX_YAML_CHARS} characters")
    try:
        data = load_yaml(yaml_text)
    except yaml.YAMLError as exc:
        raise DomainSpecError(f"domain.yaml is not valid YAML: {exc}") from exc
    if not isinstance(data, Mapping):
        raise DomainSpecError("domain.yaml must be a mapping")
    domain_id = _require_str(data, "id")
    if not DOMAIN_ID.match(domain_id):
        raise DomainSpecError(
            f"domain id {domain_id!r} must match {DOMAIN_ID.pattern} (lower case, digits, - or _)"
        )
    if expected_id is not None and domain_id != expected_id:
        raise DomainSpecError(f"domain.yaml id '{domain_id}' differs from its folder '{expected_id}'")
    try:
        model = parse_domain(pddl_text)
    except PDDLParseError as exc:
        raise PDDLParseError(f"domain '{domain_id}': {exc}") from exc
    if expected_id is not None and model.name != domain_id:
        raise DomainSpecError(
            f"the PDDL domain is named '{model.name}' but domain.yaml says id '{domain_id}'"
        )
    glossary = parse_glossary(data)
    _check_glossary(model, glossary)
    planner = data.get("planner") or {}
    if not isinstance(planner, Mapping):
        raise DomainSpecError("domain.yaml: 'planner' must be a mapping")
    config = planner.get("config", DEFAULT_CONFIG)
    if not isinstance(config, str) or config not in CONFIGS:
        raise DomainSpecError(
            f"domain.yaml: planner.config {config!r} is not one of {', '.join(CONFIGS)}"
        )
    # A domain that chose another config (an optimal one, say) keeps it unless it names a portfolio.
    portfolio = planner.get("portfolio", DEFAULT_PORTFOLIO if config == DEFAULT_CONFIG else None)
    if portfolio is not None and (not isinstance(portfolio, str) or portfolio not in PORTFOLIOS):
        raise DomainSpecError(
            f"domain.yaml: planner.portfolio {portfolio!r} is not one of {', '.join(PORTFOLIOS)}"
        )
    quality, quality_budget_s = _quality(planner)
    example_task, example_extraction = _example(data)
    scene_graph = data.get("scene_graph")
    if scene_graph is not None:
        _check_scene_graph(model, scene_graph)
    aliases = data.get("aliases") or []
    if not isinstance(aliases, list) or not all(isinstance(a, str) for a in aliases):
        raise DomainSpecError("domain.yaml: 'aliases' must be a list of names")
    return DomainSpec(
        id=domain_id,
        title=_require_str(data, "title"),
        description=_require_str(data, "description"),
        planner_config=config,
        model=model,
        glossary=glossary,
        example_task=example_task,
        example_extraction=example_extraction,
        scene_graph=scene_graph,
        aliases=tuple(aliases),
        replan_portfolio=portfolio,
        quality=quality,
        quality_budget_s=quality_budget_s,
        pddl_text=pddl_text,
        yaml_text=yaml_text,
    )


def load_domain_dir(folder: Path) -> DomainSpec:
    """Read ``folder/domain.pddl`` and ``folder/domain.yaml``; the folder name is the id."""
    try:
        pddl_text = (folder / "domain.pddl").read_text(encoding="utf-8")
        yaml_text = (folder / "domain.yaml").read_text(encoding="utf-8")
    except OSError as exc:
        raise DomainSpecError(f"cannot read domain folder {folder}: {exc}") from exc
    return load_domain(pddl_text, yaml_text, expected_id=folder.name)
