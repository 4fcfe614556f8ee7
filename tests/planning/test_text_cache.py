"""The text-keyed cache behind parsed domains: bounded by the texts' total length."""

from __future__ import annotations

import threading
from collections.abc import Callable

import pytest

from app.planning.model.pddl import PARSED_DOMAINS, parse_domain
from app.planning.model.text_cache import TextCache


def _counting() -> tuple[list[str], TextCache[str]]:
    computed: list[str] = []
    return computed, TextCache(max_chars=10, max_entry_chars=6)


def _upper(computed: list[str]) -> Callable[[str], str]:
    def compute(text: str) -> str:
        computed.append(text)
        return text.upper()
    return compute


def test_a_kept_text_is_computed_once() -> None:
    computed, cache = _counting()
    assert cache.get("abc", _upper(computed)) == "ABC"
    assert cache.get("abc", _upper(computed)) == "ABC"
    assert computed == ["abc"] and len(cache) == 1 and cache.chars == 3


def test_the_oldest_texts_go_once_the_total_is_over_the_bound() -> None:
    computed, cache = _counting()
    compute = _upper(computed)
    for text in ("aaaa", "bbbb", "cc"):  # 10 chars: all kept
        cache.get(text, compute)
    cache.get("aaaa", compute)  # now the most recent
    cache.get("ddd", compute)  # 13 > 10: the oldest ("bbbb") goes
    assert cache.chars == 9 and len(cache) == 3
    computed.clear()
    for text in ("aaaa", "cc", "ddd"):
        cache.get(text, compute)
    assert computed == []
    cache.get("bbbb", compute)
    assert computed == ["bbbb"]


def test_a_text_over_the_entry_bound_is_never_kept() -> None:
    computed, cache = _counting()
    compute = _upper(computed)
    assert cache.get("x" * 7, compute) == "X" * 7
    cache.get("x" * 7, compute)
    assert len(computed) == 2 and len(cache) == 0 and cache.chars == 0


def test_an_error_is_not_kept() -> None:
    cache: TextCache[str] = TextCache(max_chars=10, max_entry_chars=5)
    calls: list[str] = []

    def failing(text: str) -> str:
        calls.append(text)
        raise ValueError("bad")

    for _ in range(2):
        with pytest.raises(ValueError):
            cache.get("abc", failing)
    assert calls == ["abc", "abc"] and len(cache) == 0


def test_threads_share_it_without_losing_count() -> None:
    cache: TextCache[int] = TextCache(max_chars=50, max_entry_chars=5)
    texts = [f"t{n:02d}" for n in range(40)]  # 120 chars in all: evictions all the time

    def work() -> None:
        for _ in range(50):
            for text in texts:
                assert cache.get(text, len) == 3

    threads = [threading.Thread(target=work) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert cache.chars == 3 * len(cache) <= 50


def test_bounds_must_make_sense() -> None:
    with pytest.raises(ValueError):
        TextCache(max_chars=5, max_entry_chars=6)
    with pytest.raises(ValueError):
        TextCache(max_chars=5, max_entry_chars=0)


def test_parsed_domains_are_shared_and_large_ones_not_kept() -> None:
    text = "(define (domain tiny) (:predicates (p)) (:action a :parameters () " \
           ":precondition (p) :effect (not (p))))"
    assert parse_domain(text) is parse_domain(text)
    padded = text + "\n" + ";" * PARSED_DOMAINS.max_entry_chars
    before = PARSED_DOMAINS.chars
    assert parse_domain(padded).name == "tiny"
    assert parse_domain(padded) is not parse_domain(padded)
    assert PARSED_DOMAINS.chars == before
