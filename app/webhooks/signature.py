"""How job webhooks are signed, and how a receiver checks them (HMAC-SHA256 under the secret).

Two signatures go with every delivery. ``X-Duplex-Signature`` covers the body alone, as it
always has. ``X-Duplex-Signature-V2`` also covers the time of the try (``X-Duplex-Timestamp``,
Unix seconds), so a receiver that checks the time can refuse a delivery someone captured and
sent again later. ``verify_webhook`` does both checks. No imports beyond the standard library:
receivers use it through ``app.client``.
"""

from __future__ import annotations

import hashlib
import hmac
import time
from collections.abc import Mapping

SIGNATURE_HEADER = "X-Duplex-Signature"
TIMESTAMP_HEADER = "X-Duplex-Timestamp"
SIGNATURE_V2_HEADER = "X-Duplex-Signature-V2"
TOLERANCE_S = 300
"""How far a delivery's time may be from the receiver's clock: retries are signed afresh."""


def sign(secret: str, body: bytes) -> str:
    """The body's signature (``X-Duplex-Signature``)."""
    return "sha256=" + hmac.new(secret.encode(), body, hashlib.sha256).hexdigest()


def sign_timestamped(secret: str, timestamp: int, body: bytes) -> str:
    """The signature of ``<timestamp>.<body>`` (``X-Duplex-Signature-V2``)."""
    signed = str(timestamp).encode() + b"." + body
    return "sha256=" + hmac.new(secret.encode(), signed, hashlib.sha256).hexdigest()


def signature_headers(secret: str, body: bytes, *, now: float | None = None) -> dict[str, str]:
    """The three headers one delivery try carries."""
    timestamp = int(time.time() if now is None else now)
    return {
        SIGNATURE_HEADER: sign(secret, body),
        TIMESTAMP_HEADER: str(timestamp),
        SIGNATURE_V2_HEADER: sign_timestamped(secret, timestamp, body),
    }


def verify_webhook(secret: str, body: bytes, headers: Mapping[str, str], *,
                   tolerance_s: float = TOLERANCE_S, now: float | None = None) -> bool:
    """Whether a delivery is genuine and fresh: its timestamped signature matches ``body``
    under ``secret``, and its time is within ``tolerance_s`` of ``now`` (default: the clock).
    ``headers`` as received; their names in any case."""
    by_name = {name.lower(): value for name, value in headers.items()}
    timestamp_text = by_name.get(TIMESTAMP_HEADER.lower(), "")
    given = by_name.get(SIGNATURE_V2_HEADER.lower(), "")
    if not timestamp_text.isdigit() or not given:
        return False
    timestamp = int(timestamp_text)
    if abs((time.time() if now is None else now) - timestamp) > tolerance_s:
        return False
    return hmac.compare_digest(sign_timestamped(secret, timestamp, body), given)
