"""Check a domain's texts before they are registered (``duplex domain check``).

Registration refuses a domain at its first problem: ``load_domain`` (the yaml fits the PDDL) and
``validate_spec`` (the worked example passes Level 1, solves, and its plan is valid). This check
runs those, and then what registration does not: the worked example's text, read back by the
offline reader, must give the example's extraction (else the rules extractor cannot read tasks
worded like it), and each predicate template, filled with sample names, must read back as that
predicate's fact alone, as an initial fact and as a goal (else two templates overlap, or the
reader does not read one). Every problem found is reported, each naming its entry.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from app.planning.check import check_extraction
from app.planning.domains.glossary import fill
from app.planning.domains.library import validate_spec
from app.planning.domains.spec import DomainSpec, DomainSpecError
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Fact
from app.planning.rules import extract_with_rules

_SAMPLE = "q{}"
"""Sample object names a template is read with (no template word looks so)."""


@dataclass(frozen=True)
class Finding:
    """One problem: the entry it is about ("example", "predicate 'on'"; "" for the texts as a
    whole, whose problem names its own place) and what is wrong."""

    where: str
    problem: str

    def __str__(self) -> str:
        return f"{self.where}: {self.problem}" if self.where else self.problem


@dataclass(frozen=True)
class DomainReport:
    """What ``check_domain`` found about a domain that loads."""

    spec: DomainSpec
    findings: tuple[Finding, ...]
    templates_read: int
    """How many predicate templates were read back."""

    @property
    def ok(self) -> bool:
        """Tell whether nothing was found."""
        return not self.findings


def _facts(items: tuple[Fact, ...]) -> set[str]:
    return {str(fact) for fact in items}


def _example_findings(spec: DomainSpec, time_limit_s: float) -> list[Finding]:
    findings = []
    try:
        validate_spec(spec, time_limit_s=time_limit_s)
    except DomainSpecError as exc:
        findings.append(Finding("example", str(exc).removeprefix(f"domain '{spec.id}': ")))
    if not spec.has_example:
        return findings
    wanted = check_extraction(spec.model, spec.example_extraction).extraction
    read = extract_with_rules(spec, spec.example_task)
    got = check_extraction(spec.model, read.extraction).extraction
    for section, ours, theirs in (("init", wanted.init, got.init),
                                  ("goal", wanted.goal, got.goal)):
        missed = sorted(_facts(ours) - _facts(theirs))
        extra = sorted(_facts(theirs) - _facts(ours))
        if missed:
            findings.append(Finding(
                "example", f"the offline reader does not read the {section} facts "
                f"{', '.join(missed)} from the task text: say each with a predicate's template"))
        if extra:
            findings.append(Finding(
                "example", f"the offline reader reads {section} facts the extraction lacks: "
                f"{', '.join(extra)}: add them to the extraction, or reword the sentence"))
    for diagnostic in read.diagnostics:
        if diagnostic.severity is Severity.ERROR:
            findings.append(Finding("example", f"the offline reader: {diagnostic.message}"))
    return findings


def _declarations(spec: DomainSpec, name: str, args: tuple[str, ...]) -> str:
    """Sentences giving each sample object its parameter's type ("q1 is a robot."): the reader
    tells templates of the same words apart by their argument types, as a task's text does."""
    said = []
    for arg, allowed in zip(args, spec.model.predicates[name].arg_types, strict=True):
        gloss = spec.glossary.types.get(allowed[0]) if allowed else None
        if gloss is not None and gloss.nouns:
            noun = gloss.nouns[0]
            said.append(f"{arg} is {'an' if noun[:1] in 'aeiou' else 'a'} {noun}.")
    return " ".join(said)


def _template_findings(spec: DomainSpec) -> tuple[list[Finding], int]:
    # Defaults state facts of every object: they are not what a template reads as.
    plain = replace(spec, glossary=replace(spec.glossary, defaults=()))
    findings, read_count = [], 0
    said_by: dict[str, str] = {}
    twice: set[str] = set()
    for name, gloss in sorted(spec.glossary.predicates.items()):
        args = tuple(_SAMPLE.format(i + 1) for i in range(spec.model.predicates[name].arity))
        for template in gloss.templates:
            other = said_by.setdefault(fill(template, args).lower(), name)
            if other != name:
                twice.add(template)
                findings.append(Finding(f"predicate '{name}'", (
                    f"template {template!r} is also a template of predicate '{other}': the "
                    "reader cannot tell which fact a sentence of it states; reword one")))
    for name, gloss in sorted(spec.glossary.predicates.items()):
        args = tuple(_SAMPLE.format(i + 1) for i in range(spec.model.predicates[name].arity))
        wanted, declared = Fact(name, args), _declarations(spec, name, args)
        # Other facts the declarations read as alone ("q1 is a color" may state one) are not the
        # template's; its own predicate's stay (levels declared alone are chained by ``next``).
        alone = extract_with_rules(plain, declared).extraction.init if declared else ()
        said_alone = {fact for fact in alone if fact.predicate != name}
        for template in gloss.templates:
            read_count += 1
            sentence = fill(template, args)
            facts: set[Fact] = set()
            for text, goal in ((f"{sentence}.", False), (f"Your goal is that {sentence}.", True)):
                read = extract_with_rules(plain, f"{declared} {text}".strip()).extraction
                facts |= set(read.goal if goal else read.init) - said_alone
            others = sorted({f.predicate for f in facts} - {name})
            if others:
                findings.append(Finding(f"predicate '{name}'", (
                    f"template {template!r} overlaps predicate '{others[0]}': {sentence!r} "
                    f"reads as {', '.join(sorted(str(f) for f in facts))}; reword one of the "
                    "two so that no sentence fits both")))
            elif wanted not in facts and template not in twice:
                findings.append(Finding(f"predicate '{name}'", (
                    f"template {template!r}: the offline reader reads nothing from "
                    f"{sentence!r}, as a fact or as a goal; reword it")))
    return findings, read_count


def check_domain(spec: DomainSpec, *, time_limit_s: float = 30.0) -> DomainReport:
    """Check a loaded domain (``load_domain`` already passed): its worked example as
    registration does, read back by the offline reader, and its predicate templates."""
    findings = _example_findings(spec, time_limit_s)
    template_findings, read_count = _template_findings(spec)
    return DomainReport(spec, (*findings, *template_findings), read_count)


__all__ = ["DomainReport", "Finding", "check_domain"]
