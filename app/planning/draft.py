"""Draft a domain's glossary from its PDDL alone, so that a user can register a domain without
writing ``domain.yaml`` first.

Every name becomes words (split on ``-``, ``_`` and camelCase as the PDDL text spells it): a type
gets its noun and plural, a predicate a template from its name, arity and parameter names and
types (``at ?t - truck ?l - location``: "{0} is at {1}"; ``handempty``: "the hand is empty";
``road ?from ?to``: "there is a road from {0} to {1}"), an action a plain-words line naming
every parameter. Two predicates' templates must never read the same sentence: the offline reader's
own template matcher checks each drafted template against all the others, and a predicate whose
template another one reads too falls back to wordings that carry its whole name.

A worked example is drafted only from a given problem (``example_problem``): its facts, and its
text said with the drafted templates. Without one the domain has no example and its prompts are
zero-shot. Every drafted entry says ``drafted: true``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import yaml

from app.planning.domains.glossary import fill
from app.planning.domains.spec import DEFAULT_CONFIG, DOMAIN_ID, DomainSpec, DomainSpecError, load_domain
from app.planning.model.diagnostics import Severity
from app.planning.model.errors import (
    ExtractionFormatError,
    GoalNotConjunctiveError,
    PlanningError,
)
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.pddl import DomainModel, parse_domain, parse_task
from app.planning.rules import extract_with_rules
from app.planning.rules.templates import compile_templates, match_clause, normalise_clause, property_words
from app.planning.rules.vocabulary import vocabulary

_PREPOSITIONS = frozenset({
    "at", "in", "on", "into", "onto", "inside", "above", "below", "under", "over", "near",
    "beside", "behind", "next", "by", "with", "of", "to", "from", "up", "down", "off", "out",
})
_ADJECTIVES = ("empty", "clear", "free", "full", "open", "closed", "ready", "done", "busy",
               "idle", "available", "clean", "dirty", "safe", "broken", "blocked", "locked",
               "lit", "on", "off", "up", "down", "alive", "dead", "hot", "cold", "wet", "dry")
_EDGES = frozenset({"road", "link", "path", "connection", "edge", "way", "route", "bridge",
                    "street", "corridor", "passage", "door", "arc", "lane", "track", "rail"})
_PLACES = frozenset({"location", "loc", "place", "room", "tile", "cell", "pos", "position",
                     "square", "city", "airport", "area", "floor", "site", "node", "spot",
                     "point", "waypoint", "depot", "station", "junction", "segment", "l", "p"})
_TO_WORDS = frozenset({"connected", "linked", "attached", "adjacent", "committed", "assigned",
                       "related", "close", "similar", "equal"})
_SLOT_WORDS = frozenset({"from", "to", "at", "in", "on", "into", "onto", "via"})
_SAMPLE = "q{}"
"""Sample object names a template is read with to check it (no template word looks so)."""


class DraftError(DomainSpecError):
    """The PDDL (or the example problem) cannot be drafted into a glossary."""


class ExampleGoalError(DraftError):
    """The example problem's goal is not a conjunction of literals, so no worked example (an
    extraction) can state it."""

    code = "goal_not_conjunctive"


def words(name: str, pddl_text: str = "") -> list[str]:
    """Split a PDDL name into lower-case words: on ``-``, ``_`` and, as ``pddl_text`` spells
    it (the parser lower-cases names), camelCase ("handEmpty": hand, empty)."""
    spelled = name
    if pddl_text:
        found = re.search(r"(?<![\w\-])" + re.escape(name) + r"(?![\w\-])", pddl_text, re.I)
        spelled = found.group(0) if found else name
    parts: list[str] = []
    for part in re.split(r"[-_\s]+", spelled):
        parts.extend(w.lower() for w in re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+", part))
    return parts or [name.lower()]


_IRREGULAR_PLURALS = {
    "person": "people", "man": "men", "woman": "women", "child": "children", "foot": "feet",
    "tooth": "teeth", "mouse": "mice", "goose": "geese", "shelf": "shelves", "half": "halves",
    "leaf": "leaves", "loaf": "loaves", "wolf": "wolves", "calf": "calves", "knife": "knives",
    "life": "lives", "wife": "wives", "thief": "thieves", "self": "selves",
}


def plural(noun: str) -> str:
    """The plural of a noun phrase (its last word): box → boxes, city → cities, truck → trucks,
    shelf → shelves, person → people."""
    head, _, last = noun.rpartition(" ")
    if last in _IRREGULAR_PLURALS:
        last = _IRREGULAR_PLURALS[last]
    elif re.search(r"(?:s|x|z|ch|sh)$", last):
        last += "es"
    elif re.search(r"[^aeiou]y$", last):
        last = last[:-1] + "ies"
    else:
        last += "s"
    return f"{head} {last}" if head else last


def _article(noun: str) -> str:
    return "an" if noun[:1] in "aeiou" else "a"


def _split_compound(parts: list[str]) -> list[str]:
    """A single word ending in a state ("handempty") reads as two: hand, empty."""
    if len(parts) != 1:
        return parts
    word = parts[0]
    for adjective in sorted(_ADJECTIVES, key=len, reverse=True):
        if word.endswith(adjective) and len(word) >= len(adjective) + 3:
            return [word[: -len(adjective)], adjective]
    return parts


def _plain(name: str) -> str:
    """A parameter or type name without ``?`` and trailing digits ("?from1" → "from")."""
    return re.sub(r"\d+$", "", name.lstrip("?").lower())


def _type_words(model: DomainModel, allowed: tuple[str, ...]) -> str:
    first = allowed[0] if allowed else "object"
    return "" if first == "object" else " ".join(words(first, model.text))


def _adjective_like(word: str) -> bool:
    return word in _ADJECTIVES or word.endswith(("ed", "able", "ible", "ful", "less"))


def _place_like(name: str, allowed: tuple[str, ...]) -> bool:
    kinds = {_plain(name), *(w for t in allowed for w in words(t))}
    return bool(kinds & _PLACES)


def _is_verb(word: str) -> bool:
    """A third-person verb ("requires", "precludes"), by its ending."""
    return len(word) > 3 and word.endswith("s") and not word.endswith(("ss", "us", "is"))


def _natural(model: DomainModel, name: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The preferred templates of a predicate, and its negated templates where the positive
    ones have no copula (the reader negates "is" by itself)."""
    sig = model.predicates[name]
    w = _split_compound(words(name, model.text))
    phrase, rest = " ".join(w), " ".join(w[1:])
    names = sig.arg_names or tuple(f"?x{i}" for i in range(sig.arity))
    if sig.arity == 0:
        if len(w) >= 2 and w[-1] in _ADJECTIVES:
            return (f"the {' '.join(w[:-1])} is {w[-1]}",), ()
        return (f"{phrase} is true",), ()
    if sig.arity == 1:
        return _unary(model, name, w, names[0]), ()
    head = w[0]
    if len(w) == 1 and head in _PREPOSITIONS:
        base = f"{{0}} is {head} {{1}}"
    elif head in _PREPOSITIONS and len(w) > 1:
        first = _type_words(model, sig.arg_types[0])
        base = (f"the {rest} {{0}} is {head} {{1}}" if rest in (first, _plain(names[0]))
                else f"{{0}} is {head} {rest} {{1}}")
    elif w[-1] in _PREPOSITIONS and len(w) > 1:
        # "crate-at ?c - crate": the name's first words say what {0} is, not where it is.
        named = " ".join(w[:-1]) in (_type_words(model, sig.arg_types[0]), _plain(names[0]))
        base = f"{{0}} is {w[-1] if named else phrase} {{1}}"
    elif head in ("is", "are") and len(w) > 1:
        base = f"{{0}} is {rest} {{1}}"
    elif phrase in _EDGES or (_plain(names[0]), _plain(names[1])) == ("from", "to"):
        base = f"there is {_article(phrase)} {phrase} from {{0}} to {{1}}"  # not a count
    elif head in ("has", "have") and len(w) > 1:
        return ((_more(model, name, f"{{0}} has {rest} {{1}}"),),
                (_more(model, name, f"{{0}} does not have {rest} {{1}}"),))
    elif head == "can" and len(w) > 1:
        return ((_more(model, name, f"{{0}} can {rest} {{1}}"),),
                (_more(model, name, f"{{0}} cannot {rest} {{1}}"),))
    elif _adjective_like(head) and len(w) == 1:
        base = f"{{0}} is {head} {'to' if head in _TO_WORDS else 'by'} {{1}}"
    elif head.endswith("ing") and len(head) > 4:
        base = f"{{0}} is {phrase} {{1}}"
    elif _is_verb(head):
        bare = head[:-1]
        return ((_more(model, name, f"{{0}} {phrase} {{1}}"),),
                (_more(model, name, f"{{0}} does not {' '.join([bare, *w[1:]])} {{1}}"),))
    else:
        base = f"the {phrase} of {{0}} is {{1}}"
    return (_more(model, name, base),), ()


def _more(model: DomainModel, name: str, base: str) -> str:
    """Add the arguments after the first two: " with {2}", "... and {3}", each after its type's
    noun where the domain is typed ("with direction {2}")."""
    sig = model.predicates[name]
    extra = []
    for i in range(2, sig.arity):
        noun = _type_words(model, sig.arg_types[i])
        extra.append(f"{noun} {{{i}}}" if noun else f"{{{i}}}")
    return base + (" with " + " and ".join(extra) if extra else "")


def _unary(model: DomainModel, name: str, w: list[str], param: str) -> tuple[str, ...]:
    allowed = model.predicates[name].arg_types[0]
    phrase, rest = " ".join(w), " ".join(w[1:])
    if w[0] in _PREPOSITIONS and len(w) > 1:
        return ((f"{rest} is {w[0]} {{0}}",) if _place_like(param, allowed)
                else (f"{{0}} is {w[0]} the {rest}",))
    if w[0] in ("is", "are") and len(w) > 1:
        # "is-at ?l": what is there is not named, only the place.
        return ((f"something is {rest} {{0}}",) if rest in _PREPOSITIONS
                else (f"{{0}} is {rest}",))
    if w[-1] in _PREPOSITIONS and len(w) > 1:
        return (f"the {' '.join(w[:-1])} is {w[-1]} {{0}}",)
    if len(w) == 1 and phrase in _PREPOSITIONS:
        # The name does not say what: "at ?x" is where something is, "in ?x" what is inside.
        return ((f"something is {phrase} {{0}}",) if phrase in ("at", "near", "by")
                else (f"{{0}} is {phrase} something",))
    static = name not in model.changed
    if static and not _adjective_like(w[-1]) and not w[-1].endswith("ing"):
        return (f"{{0}} is {_article(phrase)} {phrase}",)
    return (f"{{0}} is {phrase}",)


def _literal(model: DomainModel, name: str) -> str:
    """A wording that carries the predicate's whole name: no other predicate's reads it."""
    arity = model.predicates[name].arity
    if arity == 0:
        return f"condition {name} is true"
    if arity == 1:
        return f"{{0}} is marked {name}"
    extra = " and ".join(f"{{{i}}}" for i in range(2, arity))
    return f"{{0}} is {name} {{1}}" + (f" with {extra}" if extra else "")


@dataclass(frozen=True)
class _Choice:
    templates: tuple[str, ...]
    negated: tuple[str, ...]


def _clashes(spec: DomainSpec) -> dict[str, str]:
    """Read every predicate's first template, filled with sample names, with the offline
    reader, as an initial fact and as a goal: a predicate whose sentence does not read back as
    exactly its fact is returned, with what read it instead ("" for nothing). So is a predicate
    whose template reads a type's declaration ("{0} is a queue {1}" reads "q1 is a queue
    state"): a task could not declare that type's objects."""
    clashing = _declaration_clashes(spec)
    for name, gloss in spec.glossary.predicates.items():
        args = tuple(_SAMPLE.format(i + 1) for i in range(spec.model.predicates[name].arity))
        sentence = fill(gloss.templates[0], args)
        for text, goal in ((f"{sentence}.", False), (f"Your goal is that {sentence}.", True)):
            read = extract_with_rules(spec, text).extraction
            facts = read.goal if goal else read.init
            if set(facts) != {Fact(name, args)}:
                others = sorted({f.predicate for f in facts if f.predicate != name})
                clashing[name] = f"predicate '{others[0]}'" if others else ""
                break
    return clashing


def _declaration_clashes(spec: DomainSpec) -> dict[str, str]:
    """The predicates a template of which reads a type's declaration sentence (as ``say_task``
    says it, with sample names), each with that type: the reader takes such a sentence for the
    predicate's fact, whatever else it looks like."""
    templates = compile_templates(spec, vocabulary(spec))
    properties = property_words(templates)
    clashing: dict[str, str] = {}
    names = [_SAMPLE.format(1), _SAMPLE.format(2)]
    for type_name, gloss in spec.glossary.types.items():
        for sentence in _declarations(gloss.nouns, names[:1]) + _declarations(gloss.nouns, names):
            for match in match_clause(templates, normalise_clause(sentence),
                                      properties=properties):
                clashing.setdefault(match.predicate, f"the declaration of type '{type_name}'")
    return clashing


def _title(domain_id: str) -> str:
    return " ".join(w.capitalize() for w in re.split(r"[-_]+", domain_id) if w)


def _say_list(names: list[str]) -> str:
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _say_fact(spec: DomainSpec, fact: Fact) -> str:
    gloss = spec.glossary.predicates[fact.predicate]
    if not fact.negated:
        return fill(gloss.templates[0], fact.args)
    if gloss.negated_templates:
        return fill(gloss.negated_templates[0], fact.args)
    template = gloss.templates[0]
    negated = re.sub(r"\bis\b", "is not", template, count=1)
    if negated == template:
        raise DraftError(f"predicate '{fact.predicate}': template {template!r} has no 'is' to "
                         "negate; add a negated_templates entry to say the negated goal")
    return fill(negated, fact.args)


def _declarations(nouns: tuple[str, ...], names: list[str]) -> tuple[str, str]:
    """A type's objects declared: plainly ("b1 is a block", "The blocks are b1 and b2"), and
    as a count that names them ("There are 2 numbers: zero and one")."""
    singular, many = nouns[0], nouns[-1]
    if len(names) == 1:
        return (f"{names[0]} is {_article(singular)} {singular}.",
                f"There is 1 {singular}: {names[0]}.")
    return f"The {many} are {_say_list(names)}.", f"There are {len(names)} {many}: {_say_list(names)}."


def _declaration(spec: DomainSpec, extraction: Extraction, type_name: str, names: list[str]
                 ) -> str:
    """The sentence declaring a type's objects: plainly where the reader reads it so, else as a
    count that names them, which names even a word the reader takes for something else ("The
    numbers are zero and one" where "{0} is zero" makes zero a property). A count counts the
    objects of the type's subtypes too, so a type with some keeps the plain sentence."""
    plain, counted = _declarations(spec.glossary.types[type_name].nouns, names)
    if any(o.type != type_name and spec.model.is_subtype(o.type or "object", (type_name,))
           for o in extraction.objects) or _declares(spec, plain, type_name, names):
        return plain
    # Where neither reads, the plain one is said (and reported unread).
    return counted if _declares(spec, counted, type_name, names) else plain


def _declares(spec: DomainSpec, sentence: str, type_name: str, names: list[str]) -> bool:
    """Whether the reader reads the sentence alone as exactly these objects of the type."""
    read = extract_with_rules(spec, sentence)
    return (set(read.extraction.objects) == {ObjectDecl(name, type_name) for name in names}
            and not read.extraction.init and not read.extraction.goal
            and all(d.severity == Severity.INFO for d in read.diagnostics))


def _names_listed(spec: DomainSpec, sentence: str, names: list[str]) -> bool:
    """Whether the reader reads the sentence alone as exactly these names (of any type)."""
    read = extract_with_rules(spec, sentence)
    return ({o.name for o in read.extraction.objects} == set(names)
            and not read.extraction.init and not read.extraction.goal
            and all(d.severity == Severity.INFO for d in read.diagnostics))


def say_task(spec: DomainSpec, extraction: Extraction) -> str:
    """Say an extraction as a task text in the domain's templates, one sentence a line: the
    objects by type noun (plain ones as "The objects are ..."), every initial fact, then the
    goal after "Your goal is that"."""
    lines: list[str] = []
    by_type: dict[str, list[str]] = {}
    for obj in extraction.objects:
        by_type.setdefault(obj.type or "object", []).append(obj.name)
    for type_name, names in by_type.items():
        if type_name in spec.glossary.types:
            lines.append(_declaration(spec, extraction, type_name, names))
    plain = [name for name in by_type.get("object", []) if "object" not in spec.glossary.types]
    listed = f"The objects are {_say_list(plain)}." if plain else ""
    # Plain objects are typed from the facts; listed, a name that is an English word ("a" of
    # blocks) is read as a name. A list the reader would not read alone is left out.
    if listed and _names_listed(spec, listed, plain):
        lines.insert(0, listed)
    lines.extend(f"{_say_fact(spec, fact)}." for fact in extraction.init)
    for number in extraction.numbers:
        template = spec.glossary.functions[number.function].templates[0]
        lines.append(f"{fill(template, (*number.args, number.value_text))}.")
    goal = [_say_fact(spec, fact) for fact in extraction.goal]
    if goal:
        lines.append(f"Your goal is that {goal[0]}.")
        lines.extend(f"{sentence}." for sentence in goal[1:])
    return "\n".join(lines) + "\n"


def _type_entries(model: DomainModel) -> dict[str, Any]:
    entries: dict[str, Any] = {}
    taken: set[str] = set()
    for type_name in sorted(t for t in model.types if t != "object"):
        singular = " ".join(words(type_name, model.text))
        nouns = [n for n in dict.fromkeys((singular, plural(singular))) if n not in taken]
        taken.update(nouns)
        parent = model.types.get(type_name)
        kind = (f", a kind of {' '.join(words(parent, model.text))}"
                if parent and parent != "object" else "")
        entry: dict[str, Any] = {"meaning": f"{_article(singular)} {singular}{kind}",
                                 "nouns": nouns or [type_name], "drafted": True}
        entries[type_name] = entry
    return entries


def _action_entries(model: DomainModel) -> dict[str, Any]:
    entries: dict[str, Any] = {}
    for name, sig in model.actions.items():
        verb = " ".join(words(name, model.text))
        if not sig.parameters:
            template = verb
        else:
            template = f"{verb} {{0}}"
            rest: list[str] = []
            for i, (param, _types) in enumerate(sig.parameters[1:], start=1):
                word = _plain(param)
                if word in _SLOT_WORDS:
                    template += f" {word} {{{i}}}"
                else:
                    rest.append(f"{{{i}}}")
            if rest:
                template += " with " + _say_list(rest)
        params = ", ".join(f"{p} ({'|'.join(t)})" for p, t in sig.parameters)
        entries[name] = {"meaning": verb + (f": {params}" if params else ""),
                         "template": template, "drafted": True}
    return entries


def _function_template(model: DomainModel, name: str) -> str:
    """"the hiring cost of {0} is {1}", "the road length from {0} to {1} is {2}": the
    arguments, then the value (slot {arity})."""
    sig = model.function_sigs[name]
    phrase = " ".join(words(name, model.text))
    slots = [f"{{{i}}}" for i in range(sig.arity)]
    value = f"{{{sig.arity}}}"
    if sig.arity == 0:
        return f"the {phrase} is {value}"
    if sig.arity == 2 and (any(_place_like(n, t) for n, t in zip(sig.arg_names, sig.arg_types,
                                                                strict=False))
                           or tuple(_plain(n) for n in sig.arg_names) == ("from", "to")):
        return f"the {phrase} from {{0}} to {{1}} is {value}"
    return f"the {phrase} of {_say_list(slots)} is {value}"


def _function_entries(model: DomainModel) -> dict[str, Any]:
    return {name: {"meaning": _function_template(model, name),
                   "templates": [_function_template(model, name)], "drafted": True}
            for name in sorted(model.function_sigs)}


def _glossary_data(model: DomainModel, choices: Mapping[str, _Choice]) -> dict[str, Any]:
    predicates: dict[str, Any] = {}
    for name, choice in choices.items():
        entry: dict[str, Any] = {"meaning": choice.templates[0],
                                 "templates": list(choice.templates)}
        if choice.negated:
            entry["negated_templates"] = list(choice.negated)
        entry["drafted"] = True
        predicates[name] = entry
    return {
        "types": _type_entries(model),
        "constants": {c: {"meaning": f"the {t if t != 'object' else 'constant'} {c}",
                          "drafted": True} for c, t in sorted(model.constants.items())},
        "predicates": predicates,
        "actions": _action_entries(model),
        **({"functions": _function_entries(model)} if model.function_sigs else {}),
    }


class _Dumper(yaml.SafeDumper):
    """Writes a text of several lines (the example's task) as a literal block."""


def _text(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
    style = "|" if "\n" in value.rstrip("\n") else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _text)


def _dump(data: Mapping[str, Any]) -> str:
    return yaml.dump(dict(data), Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)




def _domain_id(model: DomainModel, domain_id: str | None) -> str:
    chosen = domain_id if domain_id is not None else model.name.lower()
    if not DOMAIN_ID.match(chosen):
        where = "the id" if domain_id is not None else f"the PDDL's domain name {model.name!r}"
        raise DraftError(f"{where} {chosen!r} is no valid domain id: it must match "
                         f"{DOMAIN_ID.pattern} (lower case, digits, - or _): choose an id of that form")
    return chosen


def _example(spec: DomainSpec, pddl_text: str, problem_text: str) -> dict[str, Any]:
    try:
        problem = parse_task(pddl_text, problem_text).problem
        extraction = Extraction.from_problem(problem)
    except GoalNotConjunctiveError as exc:
        raise ExampleGoalError(f"example_problem: {exc}; give a problem whose goal is a "
                               "conjunction of facts, or leave it out") from exc
    except ExtractionFormatError as exc:
        raise DraftError(f"example_problem: {exc}") from exc
    except PlanningError as exc:
        raise DraftError(f"example_problem: {exc}") from exc
    return {"task": say_task(spec, extraction), "extraction": extraction.to_json(),
            "drafted": True}


def _choose(pddl_text: str, model: DomainModel, head: dict[str, Any]) -> dict[str, _Choice]:
    """Pick each predicate's template: its natural wording unless the reader cannot tell it
    from another predicate's, then the literal one. Raises ``DraftError``."""
    choices = {name: _Choice(*_natural(model, name)) for name in sorted(model.predicates)}
    for _round in range(3):
        data = {**head, **_glossary_data(model, choices)}
        spec = load_domain(pddl_text, _dump(data))
        clashing = _clashes(spec)
        if not clashing:
            return choices
        for name in clashing:
            literal = _literal(model, name)
            if choices[name].templates[0] == literal:
                other = clashing[name]
                raise DraftError(
                    f"predicate '{name}': its drafted template {literal!r} "
                    + (f"also reads as {other}" if other else "reads as nothing")
                    + "; write its glossary entry yourself (send 'yaml')")
            choices[name] = _Choice((literal,), ())
    raise DraftError("the drafted templates still overlap after falling back to literal ones")


def draft_yaml(pddl_text: str, *, domain_id: str | None = None,
               example_problem: str | None = None) -> str:
    """Draft ``domain.yaml`` for a PDDL domain: id (``domain_id``, else the PDDL's domain name),
    glossary, planner config and, from ``example_problem``, a worked example; every drafted entry
    says ``drafted: true``. Raises ``DraftError`` or ``PDDLParseError``."""
    model = parse_domain(pddl_text)
    chosen = _domain_id(model, domain_id)
    head: dict[str, Any] = {
        "id": chosen,
        "title": _title(chosen),
        "description": (f"Drafted from the PDDL domain '{model.name}' ({len(model.types) - 1} "
                        f"types, {len(model.predicates)} predicates, {len(model.actions)} "
                        "actions). Entries marked drafted: true were written from the PDDL's "
                        "names; reword them where they read wrongly."),
        "planner": {"config": DEFAULT_CONFIG},
    }
    choices = _choose(pddl_text, model, head)
    data: dict[str, Any] = {**head, **_glossary_data(model, choices)}
    if example_problem is not None:
        spec = load_domain(pddl_text, _dump(data))
        data["example"] = _example(spec, pddl_text, example_problem)
    return _dump(data)


def draft_domain(pddl_text: str, *, domain_id: str | None = None,
                 example_problem: str | None = None) -> tuple[str, DomainSpec]:
    """``draft_yaml``, and the domain it loads as. Raises ``DraftError`` or ``PDDLParseError``."""
    text = draft_yaml(pddl_text, domain_id=domain_id, example_problem=example_problem)
    return text, load_domain(pddl_text, text)

