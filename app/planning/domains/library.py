"""The set of domains the service knows: built-ins from ``domains/`` plus registered ones.

Every domain is validated before it is accepted: its yaml matches its PDDL (``domain_spec``),
its worked example passes Level 1 without errors, and the example solves with the domain's
planner config to a plan our validator accepts. The start-up refuses to run otherwise.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from app.planning.check import check_extraction
from app.planning.domains.spec import DomainSpec, DomainSpecError, load_domain, load_domain_dir
from app.planning.downward.solve import Outcome, SolverLimits, planner_version, solve
from app.planning.mapper import to_problem_pddl
from app.planning.validate.validator import validate_texts

EXAMPLE_TIME_LIMIT_S = 30.0


def validate_spec(spec: DomainSpec, *, time_limit_s: float = EXAMPLE_TIME_LIMIT_S) -> None:
    """Check the worked example: Level 1 clean, solvable, plan valid. Raises ``DomainSpecError``.

    A domain without one (drafted from its PDDL alone) has nothing to solve: its texts agreeing
    (``load_domain``) is all there is to check."""
    _validate_cached(spec.pddl_text, spec.yaml_text, time_limit_s)


@functools.lru_cache(maxsize=256)
def _validate_cached(pddl_text: str, yaml_text: str, time_limit_s: float) -> str:
    # Keyed by the texts: the same domain is validated once per process, however many app
    # instances (tests, workers) load it.
    spec = load_domain(pddl_text, yaml_text)
    digest = hashlib.sha256((pddl_text + yaml_text).encode()).hexdigest()
    if not spec.has_example:
        return digest
    checked = check_extraction(spec.model, spec.example_extraction)
    errors = [d for d in checked.diagnostics if d.severity == "error"]
    if errors:
        raise DomainSpecError(
            f"domain '{spec.id}': the worked example fails Level 1: "
            + "; ".join(d.message for d in errors[:5])
        )
    problem = to_problem_pddl(spec.model, checked.extraction, problem_name="example")
    result = solve(
        spec.pddl_text, problem, config=spec.planner_config,
        limits=SolverLimits(time_limit_s=time_limit_s),
    )
    if result.outcome is not Outcome.SOLVED:
        raise DomainSpecError(
            f"domain '{spec.id}': the worked example does not solve with "
            f"'{spec.planner_config}': {result.outcome}: {result.message}"
        )
    verdict = validate_texts(spec.pddl_text, problem, list(result.plan))
    if not verdict.valid:
        raise DomainSpecError(
            f"domain '{spec.id}': the planner's plan for the worked example is invalid: "
            f"{verdict.reason}"
        )
    return digest


@dataclass(frozen=True)
class DomainLibrary:
    builtin: Mapping[str, DomainSpec]

    def get(self, name: str) -> DomainSpec | None:
        """Return the built-in domain with this id or alias, or None."""
        return self.by_id(name) or self.by_alias(name)

    def by_id(self, name: str) -> DomainSpec | None:
        """Return the built-in domain with exactly this id, or None."""
        return self.builtin.get(name)

    def by_alias(self, name: str) -> DomainSpec | None:
        """Return the built-in domain that lists this name among its aliases, or None."""
        return next((spec for spec in self.builtin.values() if name in spec.aliases), None)

    def is_builtin(self, spec: DomainSpec) -> bool:
        """Whether ``spec`` is one of the built-ins (not a registered domain)."""
        return self.builtin.get(spec.id) is spec

    def __iter__(self) -> Iterator[DomainSpec]:
        return iter(self.builtin[k] for k in sorted(self.builtin))

    def __len__(self) -> int:
        return len(self.builtin)


@functools.lru_cache(maxsize=1)
def _code_stamp() -> str:
    """A hash of the planning core's own source: a new checker or validator re-validates."""
    digest = hashlib.sha256()
    # Every subpackage of the core counts: a glob of this folder alone would miss most of it.
    core = Path(__file__).resolve().parents[1]
    for source in sorted(core.rglob("*.py")):
        digest.update(source.read_bytes())
    return digest.hexdigest()


def _stamp(spec: DomainSpec) -> str:
    """What a validation depends on: the two texts, the planner build and the core's code."""
    text = "\0".join((spec.pddl_text, spec.yaml_text, planner_version(), _code_stamp()))
    return hashlib.sha256(text.encode()).hexdigest()


def _validate_with_cache(spec: DomainSpec, cache_dir: Path | None) -> None:
    # Solving every worked example costs seconds at each start; a domain whose texts and
    # planner are unchanged since its last successful validation need not be solved again.
    marker = cache_dir / f"domain-{spec.id}-{_stamp(spec)}.ok" if cache_dir else None
    if marker is not None and marker.is_file():
        return
    validate_spec(spec)
    if marker is not None:
        try:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text(spec.id + "\n", encoding="utf-8")
        except OSError:
            pass  # a read-only cache only costs the next start its time


def load_library(folder: Path, *, validate: bool = True,
                 cache_dir: Path | None = None) -> DomainLibrary:
    """Load and validate every ``folder/<id>/`` domain. Raises on the first bad one.

    ``cache_dir`` remembers domains already validated (by the hash of their texts and the
    planner version), so restarts skip re-solving unchanged worked examples."""
    specs: dict[str, DomainSpec] = {}
    if not folder.is_dir():
        raise DomainSpecError(f"domains folder {folder} does not exist")
    for child in sorted(p for p in folder.iterdir() if (p / "domain.yaml").is_file()):
        spec = load_domain_dir(child)
        if validate:
            _validate_with_cache(spec, cache_dir)
        specs[spec.id] = spec
    if not specs:
        raise DomainSpecError(f"no domains found in {folder}")
    return DomainLibrary(builtin=MappingProxyType(specs))
