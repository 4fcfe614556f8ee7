"""Webhook signatures: what the service sends (``signature_headers``) and what a receiver
checks (``verify_webhook``): the body, the time of the try, and the secret."""

from __future__ import annotations

import hashlib
import hmac

from app.client import verify_webhook
from app.webhooks.signature import TOLERANCE_S, sign, signature_headers

SECRET = "s3cret"
BODY = b'{"event":"job.finished","job_id":"abc","status":"succeeded"}'
NOW = 1_800_000_000.0


def test_the_headers_sign_the_body_and_the_time() -> None:
    headers = signature_headers(SECRET, BODY, now=NOW)
    assert headers["X-Duplex-Timestamp"] == "1800000000"
    assert headers["X-Duplex-Signature"] == "sha256=" + hmac.new(
        SECRET.encode(), BODY, hashlib.sha256).hexdigest() == sign(SECRET, BODY)
    assert headers["X-Duplex-Signature-V2"] == "sha256=" + hmac.new(
        SECRET.encode(), b"1800000000." + BODY, hashlib.sha256).hexdigest()


def test_a_genuine_fresh_delivery_verifies_whatever_the_header_case() -> None:
    headers = signature_headers(SECRET, BODY, now=NOW)
    assert verify_webhook(SECRET, BODY, headers, now=NOW + 10)
    assert verify_webhook(SECRET, BODY, {k.lower(): v for k, v in headers.items()}, now=NOW)
    assert verify_webhook(SECRET, BODY, headers, now=NOW - TOLERANCE_S)  # a clock a bit behind


def test_a_replayed_tampered_or_forged_delivery_does_not() -> None:
    headers = signature_headers(SECRET, BODY, now=NOW)
    assert not verify_webhook(SECRET, BODY, headers, now=NOW + TOLERANCE_S + 1)  # too old
    assert not verify_webhook(SECRET, BODY.replace(b"succeeded", b"failed"), headers, now=NOW)
    assert not verify_webhook("other", BODY, headers, now=NOW)
    # The time is signed: moving it to now breaks the signature.
    moved = headers | {"X-Duplex-Timestamp": str(int(NOW) + 3600)}
    assert not verify_webhook(SECRET, BODY, moved, now=NOW + 3600)


def test_missing_or_malformed_headers_do_not_verify() -> None:
    headers = signature_headers(SECRET, BODY, now=NOW)
    for name in ("X-Duplex-Timestamp", "X-Duplex-Signature-V2"):
        assert not verify_webhook(SECRET, BODY, {k: v for k, v in headers.items() if k != name},
                                  now=NOW)
    for bad in ("", "soon", "-5", "1.5e9"):
        assert not verify_webhook(SECRET, BODY, headers | {"X-Duplex-Timestamp": bad}, now=NOW)
    assert not verify_webhook(SECRET, BODY, {}, now=NOW)
