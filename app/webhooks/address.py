"""Where a job's webhook may be delivered: public unicast addresses only, unless the operator
allows more (``DUPLEX_WEBHOOK_ALLOW_PRIVATE``, ``DUPLEX_WEBHOOK_ALLOW``).

A webhook URL is the client's, and the service calls it from inside the operator's network:
without this rule any tenant could have it call loopback services, the cloud metadata address or
the private network (SSRF). The rule is applied twice. At submission, to what the URL alone
decides (credentials in it, a literal address: ``url_refusal``); at delivery, to every address
its host resolves to, and the connection then goes to the address that was checked, never to a
second lookup (``app.webhooks.deliver``). Standard library only, like ``app.webhooks.signature``.
"""

from __future__ import annotations

import enum
import ipaddress
import re
import socket
from collections.abc import Iterable
from dataclasses import dataclass
from urllib.parse import urlsplit

IPAddress = ipaddress.IPv4Address | ipaddress.IPv6Address
IPNetwork = ipaddress.IPv4Network | ipaddress.IPv6Network

ALLOW_HINT = "DUPLEX_WEBHOOK_ALLOW_PRIVATE=1 or DUPLEX_WEBHOOK_ALLOW lets the server deliver there"

_HOST_NAME = re.compile(r"^(?=.{1,253}$)[a-z0-9]([a-z0-9-]{0,61}[a-z0-9])?"
                        r"(\.[a-z0-9]([a-z0-9-]{0,61}[a-z0-9])?)*$")
_NAT64 = ipaddress.IPv6Network("64:ff9b::/96")
# Special-purpose blocks (RFC 6890 registries) that are not globally reachable but that some
# Python 3.11 patch releases' ``ipaddress`` still calls global.
_NOT_GLOBAL: tuple[IPNetwork, ...] = tuple(ipaddress.ip_network(block) for block in (
    "100.64.0.0/10", "192.0.0.0/24", "192.88.99.0/24", "198.18.0.0/15",
    "64:ff9b:1::/48", "100::/64", "2001:db8::/32", "fec0::/10",
))


class AddressKind(enum.StrEnum):
    """Why an address is not a public unicast one: the word a refusal names it by."""

    UNSPECIFIED = "unspecified"
    LOOPBACK = "loopback"
    LINK_LOCAL = "link-local"
    MULTICAST = "multicast"
    PRIVATE = "private"
    RESERVED = "reserved"
    NOT_GLOBAL = "non-global"


NEVER_ALLOWED = frozenset({AddressKind.UNSPECIFIED, AddressKind.MULTICAST})
"""Kinds no setting opens: TCP to a multicast group means nothing, and 0.0.0.0 or :: reach the
local host itself."""


class WebhookRefused(Exception):
    """The webhook URL, or an address its host resolves to, is refused by the address policy."""


def embedded_ipv4(address: ipaddress.IPv6Address) -> ipaddress.IPv4Address | None:
    """The IPv4 address that a v4-mapped (``::ffff:a.b.c.d``), NAT64 (``64:ff9b::/96``) or 6to4
    (``2002::/16``) address reaches, or None for any other address."""
    if address.ipv4_mapped is not None:
        return address.ipv4_mapped
    if address in _NAT64:
        return ipaddress.IPv4Address(int(address) & 0xFFFF_FFFF)
    return address.sixtofour


def address_kind(address: IPAddress) -> AddressKind | None:
    """Say why ``address`` is not a public unicast address, or None when it is one. An IPv6
    address that carries an IPv4 address is judged by the IPv4 address it reaches."""
    if isinstance(address, ipaddress.IPv6Address):
        inner = embedded_ipv4(address)
        if inner is not None:
            return address_kind(inner)
    checks = (
        (address.is_unspecified, AddressKind.UNSPECIFIED),
        (address.is_loopback, AddressKind.LOOPBACK),
        (address.is_link_local, AddressKind.LINK_LOCAL),
        (address.is_multicast, AddressKind.MULTICAST),
        (address.is_private, AddressKind.PRIVATE),
        (address.is_reserved, AddressKind.RESERVED),
        (not address.is_global or any(address in block for block in _NOT_GLOBAL),
         AddressKind.NOT_GLOBAL),
    )
    return next((kind for refused, kind in checks if refused), None)


def normal_host(host: str) -> str:
    """A host name as the policy compares it: lower case, without the root's trailing dot."""
    return host.lower().removesuffix(".")


def literal_address(host: str) -> IPAddress | None:
    """The address a host written as a number stands for, or None for a name. Besides the usual
    forms this reads the ones the C resolver accepts too (``2130706433``, ``0x7f000001``,
    ``127.1``, ``0177.0.0.1``), so no spelling of an address passes for a name."""
    bare = host.removeprefix("[").removesuffix("]")
    try:
        return ipaddress.ip_address(bare)
    except ValueError:
        pass
    if not re.fullmatch(r"[0-9a-fA-FxX.]+", bare):
        return None
    try:
        return ipaddress.IPv4Address(socket.inet_aton(bare))
    except OSError:
        return None


@dataclass(frozen=True)
class AddressPolicy:
    """Which non-public addresses webhooks may still reach. The default reaches public ones only."""

    allow_private: bool = False
    """Every unicast address is allowed (loopback, private and link-local included)."""
    networks: tuple[IPNetwork, ...] = ()
    """Addresses in these networks are allowed."""
    hosts: frozenset[str] = frozenset()
    """Whatever unicast address these host names resolve to is allowed."""

    @classmethod
    def parse(cls, *, allow_private: bool, allow: Iterable[str]) -> AddressPolicy:
        """Build the policy from the settings' words: each ``allow`` entry a network (CIDR or a
        single address) or a host name. Raise ValueError naming an entry that is neither."""
        networks: list[IPNetwork] = []
        hosts: set[str] = set()
        for entry in allow:
            try:
                networks.append(ipaddress.ip_network(entry.strip(), strict=False))
                continue
            except ValueError:
                pass
            host = normal_host(entry.strip())
            if not _HOST_NAME.match(host) or literal_address(host) is not None:
                raise ValueError(f"{entry!r} is neither a network (CIDR) nor a host name")
            hosts.add(host)
        return cls(allow_private=allow_private, networks=tuple(networks), hosts=frozenset(hosts))

    def refusal(self, address: IPAddress, *, host: str) -> AddressKind | None:
        """The kind of ``address`` (one that ``host`` named or resolved to) when the policy
        refuses a connection to it, or None when the connection may go ahead."""
        kind = address_kind(address)
        if kind is None:
            return None
        if kind in NEVER_ALLOWED:
            return kind
        if self.allow_private or normal_host(host) in self.hosts:
            return None
        inner = embedded_ipv4(address) if isinstance(address, ipaddress.IPv6Address) else None
        if any(address in network or (inner is not None and inner in network)
               for network in self.networks):
            return None
        return kind


def url_refusal(url: str, policy: AddressPolicy) -> str | None:
    """Why ``url`` is refused on its own words (not http(s), credentials in it, a literal address
    the policy refuses), or None when only its resolution at delivery can tell."""
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https"):
        return "a webhook URL must be http or https"
    if "@" in parts.netloc:
        # Credentials would be stored and shown with the job; the signature is the
        # authentication. '@' is also where parsers disagree on which part is the host.
        return ("a webhook URL may not carry credentials (user:password@host): the receiver "
                "authenticates a delivery by its X-Duplex-Signature")
    host = parts.hostname
    if not host:
        return "the webhook URL names no host"
    address = literal_address(host)
    if address is None:
        return None
    kind = policy.refusal(address, host=host)
    return None if kind is None else refusal_text(address, kind)


def refusal_text(address: IPAddress, kind: AddressKind, *, host: str | None = None) -> str:
    """Say why a delivery to ``address`` (``host``'s, when a name resolved to it) is refused."""
    where = f"{host} resolves to {address}, which" if host else f"the webhook address {address}"
    if kind in NEVER_ALLOWED:
        return f"{where} is {kind}: no webhook is delivered there"
    return f"{where} is {kind}: webhooks go to public addresses ({ALLOW_HINT})"
