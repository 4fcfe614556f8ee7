"""The offline rule-based extractor (``extractor``): plainly worded task text read into an
extraction by the domain's glossary alone."""

from app.planning.rules.accounting import SENTENCE_ACCOUNT
from app.planning.rules.extractor import MAX_COUNTED_OBJECTS, RulesResult, extract_with_rules, text_names
from app.planning.rules.sentences import Sentence, read_sentences, split_sentences

__all__ = [
    "MAX_COUNTED_OBJECTS", "SENTENCE_ACCOUNT", "RulesResult", "Sentence", "extract_with_rules",
    "read_sentences", "split_sentences", "text_names",
]
