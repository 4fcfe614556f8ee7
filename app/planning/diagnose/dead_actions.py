"""Actions that never fire: a minimal set of their preconditions that never hold (together)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnose.common import capped_diagnostic
from app.planning.diagnose.reachability import Exploration
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import ParsedTask

# The precondition join is a backtracking search; a node budget bounds pathological schemas
# (an unknown answer only makes an explanation less minimal, never wrong).
_JOIN_NODE_BUDGET = 20_000


_TYPE_PREFIX = "type@"


# --- actions that never fire -------------------------------------------------------------------


def positive_literals(condition: Any) -> list[Any]:
    """The positive literals of a normalised precondition (a conjunction of literals)."""
    if isinstance(condition, fd_pddl.ExistentialCondition):
        condition = condition.parts[0]
    parts = condition.parts if isinstance(condition, fd_pddl.Conjunction) else (condition,)
    return [p for p in parts if isinstance(p, fd_pddl.Literal) and not p.negated]


def never_applicable(task: ParsedTask, exploration: Exploration, limit: int) -> list[Diagnostic]:
    variants: dict[str, list[Any]] = defaultdict(list)
    fired: set[str] = set()
    for action, params in exploration.action_params.items():
        variants[action.name].append(action)
        if params:
            fired.add(action.name)
    found: list[Diagnostic] = []
    index = _FactIndex(exploration.facts)
    for name in task.domain.actions:
        if name in fired or name not in variants:
            continue
        blockers: list[str] = []
        together = False
        for action in variants[name]:
            atoms, jointly = _blockers(action, index)
            together = together or jointly
            blockers.extend(b for b in atoms if b not in blockers)
        parameters = " ".join(f"{p.name} - {p.type_name}" for p in variants[name][0].parameters)
        if blockers:
            never = (
                "these preconditions never hold together for the same objects"
                if together
                else "these preconditions are never true for any objects"
            )
            message = (
                f"action {name} ({parameters}) can never run, even ignoring delete effects: "
                + never
            )
        else:
            message = (
                f"action {name} ({parameters}) can never run; its preconditions hold, so its "
                "cost or a quantified condition has no initial value"
            )
        # An action that never fires is a symptom, not proof: many solvable problems have one.
        found.append(capped_diagnostic("action_never_applicable", message, blockers, limit, Severity.WARNING))
    return found


class _FactIndex:
    """Relaxed-reachable facts by predicate, indexed by (position, value) for the join."""

    def __init__(self, facts: Mapping[str, frozenset[tuple[str, ...]]]) -> None:
        self._all: dict[str, list[tuple[str, ...]]] = {p: sorted(v) for p, v in facts.items()}
        self._by_arg: dict[tuple[str, int, str], list[tuple[str, ...]]] = defaultdict(list)
        for predicate, tuples in self._all.items():
            for fact in tuples:
                for pos, value in enumerate(fact):
                    self._by_arg[(predicate, pos, value)].append(fact)

    def matching(self, predicate: str, pattern: Sequence[str | None]) -> list[tuple[str, ...]]:
        """Return the facts of ``predicate`` that agree with every bound (non-None) argument."""
        candidates = self._all.get(predicate, [])
        for pos, want in enumerate(pattern):
            if want is not None:
                narrowed = self._by_arg.get((predicate, pos, want), [])
                if len(narrowed) < len(candidates):
                    candidates = narrowed
        return [
            fact
            for fact in candidates
            if len(fact) == len(pattern)
            and all(want is None or want == got for want, got in zip(pattern, fact, strict=True))
        ]


class _BudgetExceeded(Exception):
    """The join search ran past its node budget: satisfiability unknown."""


def _conjunction(action: Any) -> list[Any]:
    """The atoms an action instance needs: its parameters' types, then its positive literals."""
    params = list(action.parameters)
    if isinstance(action.precondition, fd_pddl.ExistentialCondition):
        params.extend(action.precondition.parameters)
    atoms: list[Any] = [p.get_atom() for p in params]
    atoms.extend(positive_literals(action.precondition))
    if isinstance(action.precondition, fd_pddl.Falsity):
        atoms.append(fd_pddl.Atom("@always-false", []))
    return atoms


def _blockers(action: Any, index: _FactIndex) -> tuple[list[str], bool]:
    """Return preconditions of an unreachable action that cannot hold, and whether only together.

    Atoms with no reachable instance at all are each reported; otherwise a minimal
    unsatisfiable subset is found by deletion (drop an atom whenever the rest still cannot be
    satisfied), type atoms tried first so that they stay only where they matter.
    """
    atoms = _conjunction(action)
    alone = [a for a in atoms if _satisfiable([a], index) is False]
    if alone:
        return [_render(a) for a in alone], False
    if _satisfiable(atoms, index) is not False:
        return [], False
    core = sorted(atoms, key=lambda a: not str(a.predicate).startswith(_TYPE_PREFIX))
    i = 0
    while i < len(core):
        trial = core[:i] + core[i + 1 :]
        if _satisfiable(trial, index) is False:
            core = trial
        else:
            i += 1
    return [_render(a) for a in core], True


def _render(atom: Any) -> str:
    predicate = str(atom.predicate)
    if predicate.startswith(_TYPE_PREFIX):
        return f"({atom.args[0]} - {predicate[len(_TYPE_PREFIX) :]})"
    return "(" + " ".join((predicate, *(str(a) for a in atom.args))) + ")"


def _satisfiable(atoms: Sequence[Any], index: _FactIndex) -> bool | None:
    """Tell whether some binding of the variables makes every atom reachable (None: unknown)."""
    binding: dict[str, str] = {}
    nodes = 0

    def pattern(atom: Any) -> list[str | None]:
        return [
            binding.get(arg) if arg.startswith("?") else arg for arg in (str(a) for a in atom.args)
        ]

    def search(remaining: list[Any]) -> bool:
        nonlocal nodes
        if not remaining:
            return True
        nodes += 1
        if nodes > _JOIN_NODE_BUDGET:
            raise _BudgetExceeded
        # First fail: the atom with the fewest matches under the current binding.
        best: tuple[int, list[tuple[str, ...]]] | None = None
        for i, atom in enumerate(remaining):
            matches = index.matching(str(atom.predicate), pattern(atom))
            if not matches:
                return False
            if best is None or len(matches) < len(best[1]):
                best = (i, matches)
        assert best is not None
        chosen, matches = best
        atom = remaining[chosen]
        rest = remaining[:chosen] + remaining[chosen + 1 :]
        for fact in matches:
            bound: list[str] = []
            consistent = True
            for arg, value in zip((str(a) for a in atom.args), fact, strict=True):
                if not arg.startswith("?"):
                    continue
                current = binding.get(arg)
                if current is None:
                    binding[arg] = value
                    bound.append(arg)
                elif current != value:
                    consistent = False
                    break
            if consistent and search(rest):
                return True
            for arg in bound:
                del binding[arg]
        return False

    try:
        return search(list(atoms))
    except _BudgetExceeded:
        return None
