"""Level 1: an extraction checked and normalised against its domain (``checker``), its facts
(``facts``) and objects (``objects``) each by their own rules."""

from app.planning.check.checker import MAX_FACTS, MAX_OBJECTS, CheckResult, check_extraction
from app.planning.check.context import glued

__all__ = ["MAX_FACTS", "MAX_OBJECTS", "CheckResult", "check_extraction", "glued"]
