"""Developer tools: the locked installs (lock.py)."""
