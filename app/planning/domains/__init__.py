"""A domain as the service knows it (``spec``: PDDL, glossary, worked example), the library of
them with their examples solved once (``library``), and what a prompt shows of one (``schema``)."""

from app.planning.domains.glossary import Glossary, GlossaryError, Picture
from app.planning.domains.library import DomainLibrary, load_library, validate_spec
from app.planning.domains.schema import extraction_schema, schema_text
from app.planning.domains.spec import (
    DEFAULT_CONFIG,
    DomainSpec,
    DomainSpecError,
    load_domain,
    load_domain_dir,
)

__all__ = [
    "DEFAULT_CONFIG", "DomainLibrary", "DomainSpec", "DomainSpecError", "Glossary", "GlossaryError",
    "Picture", "extraction_schema", "load_domain", "load_domain_dir", "load_library", "schema_text",
    "validate_spec",
]
