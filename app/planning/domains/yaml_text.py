"""Read ``domain.yaml`` with every mapping key kept as the string it is written as.

YAML 1.1 (PyYAML's safe loader) resolves a plain ``on:``, ``off:``, ``yes:``, ``no:`` or
``null:`` key to a boolean or None, so a predicate named ``on`` would vanish from its glossary
as ``True``. Keys here are names (of types, predicates, actions, sections), never values.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import yaml


class _NameKeyLoader(yaml.SafeLoader):
    """The safe loader, with a scalar mapping key read as its text ("on", not True)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Hashable, Any]:
        self.flatten_mapping(node)  # merge keys (``<<``) first, as the safe loader does
        mapping: dict[Hashable, Any] = {}
        for key_node, value_node in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key: Any = key_node.value
            else:
                key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    "found an unhashable key", key_node.start_mark)
            mapping[key] = self.construct_object(value_node, deep=deep)
        return mapping


def load_yaml(text: str) -> Any:
    """Parse YAML text safely, every scalar mapping key a string. Raises ``yaml.YAMLError``."""
    return yaml.load(text, Loader=_NameKeyLoader)
