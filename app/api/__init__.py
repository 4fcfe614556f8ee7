"""The HTTP edge: routers per resource (``routes``), their dependencies (``deps``), who is calling
(``auth``), request and response bodies (``schemas``, checked by ``text_checks``), how rows are
shown (``views``), errors as problem details (``errors``), middleware, and event streams."""
