"""Time the offline rule extractor against the size of the text it reads.

Two shapes of text, each at every size: distinct sentences ("b0 is on the table. b1 is on the
table. ...": one new object a sentence) and one sentence repeated. A reader linear in the number
of sentences takes the same time per sentence at every size; the last column shows it.

    python perf/extract_curve.py [--sizes 10000 30000 100000] [--domain blocksworld] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.config import BUILTIN_DOMAINS_DIR
from app.planning import extract_with_rules, load_library
from app.planning.rules import split_sentences

REPEATED = "b1 is on the table."
DEFAULT_SIZES = (10_000, 30_000, 100_000)


@dataclass(frozen=True)
class Point:
    shape: str
    chars: int
    sentences: int
    objects: int
    seconds: float

    @property
    def us_per_sentence(self) -> float:
        return 1e6 * self.seconds / max(self.sentences, 1)


def distinct(chars: int) -> str:
    """Sentences "b{i} is on the table.", each naming a new block, up to ``chars``."""
    parts: list[str] = []
    size = 0
    while size < chars:
        part = f"b{len(parts)} is on the table."
        parts.append(part)
        size += len(part) + 1
    return " ".join(parts)


def repeated(chars: int) -> str:
    """One sentence over and over, up to ``chars``."""
    count = -(-(chars + 1) // (len(REPEATED) + 1))  # the least that reaches ``chars``
    return " ".join([REPEATED] * count)


SHAPES: dict[str, Callable[[int], str]] = {"distinct": distinct, "repeated": repeated}


def measure(domain: str, sizes: tuple[int, ...]) -> list[Point]:
    library = load_library(BUILTIN_DOMAINS_DIR, cache_dir=None)
    spec = library.get(domain)
    if spec is None:
        raise SystemExit(f"unknown domain '{domain}'")
    # The first call compiles the glossary and reads the worked example: not the text's cost.
    extract_with_rules(spec, REPEATED)
    points: list[Point] = []
    for shape, make in SHAPES.items():
        for chars in sizes:
            text = make(chars)
            started = time.perf_counter()
            result = extract_with_rules(spec, text)
            seconds = time.perf_counter() - started
            points.append(Point(shape, len(text), len(split_sentences(text)),
                                len(result.extraction.objects), seconds))
    return points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES),
                        help="text sizes in characters")
    parser.add_argument("--domain", default="blocksworld", help="built-in domain id")
    parser.add_argument("--json", action="store_true", help="one JSON object a line")
    args = parser.parse_args()
    points = measure(args.domain, tuple(args.sizes))
    if args.json:
        for point in points:
            print(json.dumps(asdict(point) | {"us_per_sentence": point.us_per_sentence}))
        return
    print(f"{'shape':<9} {'chars':>9} {'sentences':>9} {'objects':>8} {'seconds':>9} "
          f"{'us/sentence':>12}")
    for p in points:
        print(f"{p.shape:<9} {p.chars:>9} {p.sentences:>9} {p.objects:>8} {p.seconds:>9.3f} "
              f"{p.us_per_sentence:>12.1f}")


if __name__ == "__main__":
    main()
