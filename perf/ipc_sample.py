"""A sample of the IPC collection laid out as benchmark suites (issue 26: "any domain").

Reads a clone of ``AI-Planning/classical-domains`` (its ``classical/`` folder: one folder a
domain, each with an ``api.py`` that lists its (domain, problem) pairs) and writes, for each
folder, its ``N`` smallest problems as a suite ``duplex bench`` and ``perf/draft_registration.py``
read: ``domain.pddl`` + ``p01.pddl`` ... where the problems share one domain, else
``p01-domain.pddl`` + ``p01.pddl`` ... (each problem brings its own).

    git clone https://github.com/AI-Planning/classical-domains /tmp/classical-domains
    .venv/bin/python perf/ipc_sample.py /tmp/classical-domains/classical /tmp/ipc-sample
    .venv/bin/python perf/draft_registration.py /tmp/ipc-sample

``api.py`` is read as data (``ast.literal_eval`` of its ``domains`` list), never run. A pair
whose file is missing (the clone left it out) is skipped; a folder with no pair left is named.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path
from typing import Any


def _pairs(folder: Path) -> list[tuple[Path, Path]]:
    """The folder's (domain, problem) files as its ``api.py`` lists them, those present."""
    tree = ast.parse((folder / "api.py").read_text(encoding="utf-8"))
    listed: list[Any] = []
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name) and node.targets[0].id == "domains"):
            listed = ast.literal_eval(node.value)
    root = folder.parent
    pairs = [(root / domain, root / problem)
             for entry in listed for domain, problem in entry.get("problems", ())]
    return [(d, p) for d, p in pairs if d.parent == folder and d.is_file() and p.is_file()]


def sample(classical: Path, out: Path, per_folder: int) -> tuple[int, list[str]]:
    """Write the suites; return how many were written and the folders left out (with why)."""
    written, left_out = 0, []
    for folder in sorted(p for p in classical.iterdir() if p.is_dir()):
        if not (folder / "api.py").is_file():
            left_out.append(f"{folder.name}: no api.py")
            continue
        pairs = sorted(_pairs(folder), key=lambda pair: (pair[1].stat().st_size, pair[1].name))
        chosen = pairs[:per_folder]
        if not chosen:
            left_out.append(f"{folder.name}: no (domain, problem) pair with both files present")
            continue
        suite = out / folder.name
        suite.mkdir(parents=True, exist_ok=True)
        shared = len({domain.read_bytes() for domain, _ in chosen}) == 1
        if shared:
            (suite / "domain.pddl").write_bytes(chosen[0][0].read_bytes())
        for k, (domain, problem) in enumerate(chosen, start=1):
            (suite / f"p{k:02d}.pddl").write_bytes(problem.read_bytes())
            if not shared:
                (suite / f"p{k:02d}-domain.pddl").write_bytes(domain.read_bytes())
        written += 1
    return written, left_out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("classical", type=Path, help="the clone's classical/ folder")
    parser.add_argument("out", type=Path, help="where to write the suites (a new folder)")
    parser.add_argument("--per-folder", type=int, default=2, help="problems a domain (default 2)")
    args = parser.parse_args(argv)
    if not args.classical.is_dir():
        print(f"ipc_sample: {args.classical} is not a folder", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.iterdir()):
        print(f"ipc_sample: {args.out} is not empty; give a new folder", file=sys.stderr)
        return 2
    written, left_out = sample(args.classical, args.out, args.per_folder)
    for reason in left_out:
        print(f"left out: {reason}")
    print(f"{written} suites written to {args.out} ({len(left_out)} folders left out)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
