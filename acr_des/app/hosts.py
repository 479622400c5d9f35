"""Which Host names the app answers to: its own address's, and the ones ``--allow-host`` adds.

Why a Host check and not only Bokeh's ``allow_websocket_origin``: Bokeh compares a websocket's
Origin with the list, but a page fetched through a name the attacker controls (DNS rebinding:
``evil.example`` first resolves to the attacker, then to 127.0.0.1) carries that same name as
Host *and* Origin, so it passed, page and websocket alike. Every request is therefore checked
at the Tornado level, before any handler runs (pages, websockets, static files): a Host that
names something else gets 403 and a one-line reason.
"""

from __future__ import annotations

import ipaddress
import re
from collections.abc import Collection, Iterable
from typing import Any

from acr_des.errors import CliError

# the names a browser on this machine uses for a server bound to 127.0.0.1
LOOPBACK_NAMES = ("127.0.0.1", "localhost")
_NAME = re.compile(r"[a-z0-9]([a-z0-9-]*[a-z0-9])?(\.[a-z0-9]([a-z0-9-]*[a-z0-9])?)*\.?")


def host_name(host: str) -> str:
    """Return the name part of a Host header value: lower case, without port or IPv6 brackets."""
    h = host.strip().lower()
    if h.startswith("["):  # [::1]:5006
        return h[1 : h.find("]")] if "]" in h else h
    name, _, port = h.rpartition(":")
    return name if name and port.isdigit() and ":" not in name else h


def check_host(name: str, option: str = "--allow-host") -> str:
    """Return ``name`` (a host name or an IP address, no port) in lower case; a one-line CliError otherwise."""
    h = name.strip().lower()
    try:
        return str(ipaddress.ip_address(h.strip("[]")))
    except ValueError:
        pass
    if not h or len(h) > 253 or not _NAME.fullmatch(h):
        raise CliError(
            f"{option} {name!r}: not a host name or IP address; allowed: a name such as myhost.lan or an "
            "address such as 192.168.1.20, without scheme, port or wildcard"
        )
    return h


def allowed_hosts(address: str, extra: Iterable[str] = ()) -> tuple[str, ...]:
    """Return the Host names the app answers to: 127.0.0.1, localhost, ``address`` and ``extra``, checked."""
    names = [*LOOPBACK_NAMES, check_host(address, "--address"), *(check_host(h) for h in extra)]
    return tuple(dict.fromkeys(names))  # in order, without repeats


def refusal(host: str, allowed: Collection[str]) -> str | None:
    """Return why a request with Host ``host`` is refused, or None when ``host`` names an allowed name."""
    if host_name(host) in allowed:
        return None
    return (
        f"Host {host!r} refused: this app answers only to {', '.join(allowed)} "
        "(acr-des app --allow-host NAME adds a name)"
    )


def guard(app: Any, allowed: Collection[str]) -> None:
    """Put the Host check in front of every route of the Tornado application ``app``.

    Tornado asks ``app.find_handler`` for the handler of each request once its headers are in
    (websocket upgrades included), so answering there refuses the request before any handler,
    and so any Bokeh or Panel code, sees it.
    """
    from tornado.web import RequestHandler

    class Refused(RequestHandler):
        def initialize(self, reason: str) -> None:
            self.reason = reason

        def prepare(self) -> None:
            self.set_status(403)
            self.set_header("Content-Type", "text/plain; charset=utf-8")
            self.finish(self.reason + "\n")

    names = tuple(allowed)
    find = app.find_handler

    def find_handler(request: Any, **kwargs: Any) -> Any:
        reason = refusal(request.host, names)
        if reason is not None:
            return app.get_handler_delegate(request, Refused, {"reason": reason})
        return find(request, **kwargs)

    app.find_handler = find_handler
