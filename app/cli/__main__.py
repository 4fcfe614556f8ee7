"""``python -m app.cli``: the same as ``duplex``."""

from app.cli import main

raise SystemExit(main())
