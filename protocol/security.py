"""CURVE on the B1-B2 link: key files, socket options, and B2's allow list (a ZAP handler).

How the link is secured (RFC 26 CurveZMQ, as libzmq implements it with libsodium):

* each board has a long-term key pair, two z85 certificate files in the ``zmq.auth`` format:
  ``NAME.key`` (the public key, may be shown to anyone) and ``NAME.key_secret`` (public and secret
  key, mode 0600, never leaves its board);
* B2's ROUTER is the CURVE server. B1's DEALER is a CURVE client that *pins* B2's public key
  (``CURVE_SERVERKEY``): a peer without B2's secret key cannot complete the handshake, so B1 never
  talks to anyone else;
* B2 asks its ZAP handler (:class:`ZapAuthenticator`, ZeroMQ's RFC 27 over ``inproc``) about
  every client that completes the handshake, and accepts only the public keys on its allow list.
  A refused client gets no reply at all, and B2 logs the refused key;
* after the handshake every frame is encrypted and authenticated (Curve25519, XSalsa20-Poly1305),
  with short-term keys per connection (forward secrecy).

Plaintext (ZeroMQ's NULL mechanism) exists for software-in-the-loop runs on one host only:
:func:`plaintext_problem` refuses it on any endpoint that is not loopback (or ``ipc``/``inproc``).

Only the standard library and pyzmq's APIs present in Debian's python3-zmq 24.0.1 are used
(``zmq.auth.load_certificate``, the CURVE_* and ZAP_DOMAIN socket options, a plain REP socket).
"""

from __future__ import annotations

import ipaddress
import logging
import os
import stat
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import zmq
import zmq.auth
import zmq.utils.z85

MODES = ("curve", "plaintext")
"""Link security modes: ``curve`` (the default everywhere) or ``plaintext`` (loopback only)."""

ZAP_DOMAIN = b"auh"
"""The ZAP domain B2's ROUTER announces; the handler refuses requests for any other."""

ZAP_ENDPOINT = "inproc://zeromq.zap.01"
"""Where libzmq sends ZAP requests (fixed by RFC 27), one handler per context."""

REFUSAL_LOG_EVERY_S = 60.0
"""A refused key is logged at once, then at most this often with a count: a stranger that keeps
reconnecting (every 2 s at ZeroMQ's backoff) cannot flood B2's journal."""

CREDENTIALS_ENV = "CREDENTIALS_DIRECTORY"


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the file and what is wrong with it."""


@dataclass(frozen=True)
class ServerCurve:
    """B2's side: its own key pair (z85, 40 bytes each) and the allowed client public keys."""

    public_key: bytes
    secret_key: bytes
    allowed: Mapping[bytes, str]
    """Allowed client public key (z85) -> the file it came from (named in B2's log)."""


@dataclass(frozen=True)
class ClientCurve:
    """B1's side: its own key pair and B2's pinned public key (z85, 40 bytes each)."""

    public_key: bytes
    secret_key: bytes
    server_key: bytes


def is_loopback(endpoint: str) -> bool:
    """True for endpoints that cannot leave this host: ``tcp://`` on 127.0.0.0/8, ``::1`` or
    ``localhost``, and ``ipc://``/``inproc://``."""
    if endpoint.startswith(("ipc://", "inproc://")):
        return True
    if not endpoint.startswith("tcp://"):
        return False
    host = endpoint[len("tcp://") :].rpartition(":")[0]
    # A connect endpoint may name its source as "SRC;DEST"; only the destination matters.
    host = host.rpartition(";")[2].strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def plaintext_problem(endpoint: str, key: str) -> str:
    """Why plaintext may not be used on ``endpoint`` ("" when it may); ``key`` names the
    endpoint's config key in the message."""
    if is_loopback(endpoint):
        return ""
    return (
        f"plaintext is allowed only on loopback, and {key} = {endpoint!r} is not; "
        'use security.mode = "curve" with keys from `auh-deploy keys`'
    )


def resolve_secret_path(path: str | Path, environ: Mapping[str, str] | None = None) -> Path:
    """The file to read for the secret key at ``path``.

    Under systemd the dynamic service user cannot read root's 0600 key files, so the unit hands
    the service a private copy with ``LoadCredential=NAME:PATH``: when ``$CREDENTIALS_DIRECTORY``
    holds a file named like ``path``'s file name, that copy is read instead.
    """
    environ = os.environ if environ is None else environ
    path = Path(path)
    directory = environ.get(CREDENTIALS_ENV)
    if directory:
        candidate = Path(directory) / path.name
        if candidate.is_file():
            return candidate
    return path


def check_private(path: Path) -> None:
    """Refuse a secret key file that its group or others may read or write (KeyFileError)."""
    try:
        mode = stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        raise KeyFileError(f"{path}: no such key file") from None
    except OSError as exc:
        raise KeyFileError(f"{path}: cannot read key file ({exc.strerror})") from None
    if mode & 0o077:
        raise KeyFileError(
            f"{path}: secret key file has mode {mode:04o}, readable or writable by group or "
            f"others; refusing it (chmod 600 {path}, and generate a new key pair if others may "
            "have read it)"
        )


def _load(path: Path) -> tuple[bytes, bytes | None]:
    try:
        public, secret = zmq.auth.load_certificate(path)
    except FileNotFoundError:
        raise KeyFileError(f"{path}: no such key file") from None
    except OSError as exc:
        raise KeyFileError(f"{path}: cannot read key file ({exc.strerror})") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise KeyFileError(f"{path}: not a ZeroMQ certificate ({exc})") from None
    if public is None or len(public) != 40:
        raise KeyFileError(f"{path}: no z85 public-key of 40 characters")
    if secret is not None and len(secret) != 40:
        raise KeyFileError(f"{path}: secret-key is not 40 z85 characters")
    return public, secret


def load_public_key(path: str | Path) -> bytes:
    """The z85 public key in the certificate file ``path`` (``NAME.key``)."""
    public, _ = _load(Path(path))
    return public


def load_key_pair(path: str | Path) -> tuple[bytes, bytes]:
    """(public, secret) z85 keys from the secret certificate ``path`` (``NAME.key_secret``),
    read from systemd's credential copy when there is one; loose permissions are refused."""
    source = resolve_secret_path(path)
    check_private(source)
    public, secret = _load(source)
    if secret is None:
        raise KeyFileError(f"{source}: no secret-key in it (is this the public .key file?)")
    derived = zmq.curve_public(secret)
    if derived != public:
        raise KeyFileError(f"{source}: its public-key does not belong to its secret-key")
    return public, secret


def load_allowed_keys(directory: str | Path) -> dict[bytes, str]:
    """Allowed client keys: the public key of every ``*.key`` file in ``directory`` (B2's allow
    list). An empty or missing directory is an error: B2 would refuse every B1."""
    directory = Path(directory)
    if not directory.is_dir():
        raise KeyFileError(f"{directory}: no such directory of allowed B1 public keys")
    allowed: dict[bytes, str] = {}
    for path in sorted(directory.glob("*.key")):
        allowed[load_public_key(path)] = path.name
    if not allowed:
        raise KeyFileError(f"{directory}: no *.key files: B2 would refuse every B1")
    return allowed


def server_curve(secret_key: str | Path, allowed_dir: str | Path) -> ServerCurve:
    """B2's CURVE material from its config (raises KeyFileError)."""
    public, secret = load_key_pair(secret_key)
    return ServerCurve(public, secret, load_allowed_keys(allowed_dir))


def client_curve(secret_key: str | Path, server_key: str | Path) -> ClientCurve:
    """B1's CURVE material from its config (raises KeyFileError)."""
    public, secret = load_key_pair(secret_key)
    return ClientCurve(public, secret, load_public_key(server_key))


def apply_server(sock: zmq.Socket, curve: ServerCurve) -> None:
    """Make ``sock`` (before bind) a CURVE server that asks the ZAP handler about each client."""
    sock.setsockopt(zmq.CURVE_SERVER, 1)
    sock.setsockopt(zmq.CURVE_PUBLICKEY, curve.public_key)
    sock.setsockopt(zmq.CURVE_SECRETKEY, curve.secret_key)
    sock.setsockopt(zmq.ZAP_DOMAIN, ZAP_DOMAIN)


def apply_client(sock: zmq.Socket, curve: ClientCurve) -> None:
    """Make ``sock`` (before connect) a CURVE client pinned to B2's public key."""
    sock.setsockopt(zmq.CURVE_SERVERKEY, curve.server_key)
    sock.setsockopt(zmq.CURVE_PUBLICKEY, curve.public_key)
    sock.setsockopt(zmq.CURVE_SECRETKEY, curve.secret_key)


def zap_reply(request: list[bytes], allowed: Mapping[bytes, str]) -> tuple[list[bytes], str]:
    """RFC 27: the reply frames to one ZAP request, and the z85 client key ("" when not CURVE).

    Request frames: version, request id, domain, address, routing id, mechanism, credentials.
    Status 200 for an allowed CURVE key in our domain, 400 for anything else.
    """
    if len(request) < 6 or request[0] != b"1.0":
        version = request[0] if request else b"1.0"
        request_id = request[1] if len(request) > 1 else b""
        return [version, request_id, b"500", b"malformed ZAP request", b"", b""], ""
    request_id, domain, mechanism = request[1], request[2], request[5]
    key = ""
    if mechanism == b"CURVE" and len(request) >= 7 and len(request[6]) == 32:
        key = zmq.utils.z85.encode(request[6]).decode()
    if domain != ZAP_DOMAIN or mechanism != b"CURVE":
        return [b"1.0", request_id, b"400", b"mechanism or domain refused", b"", b""], key
    if key.encode() not in allowed:
        return [b"1.0", request_id, b"400", b"key not allowed", b"", b""], key
    return [b"1.0", request_id, b"200", b"OK", key.encode(), b""], key


class ZapAuthenticator:
    """B2's ZAP handler: a thread with a REP socket on :data:`ZAP_ENDPOINT` that lets through
    only the allowed CURVE keys and logs every refusal (rate-limited per key).

    Start it before the CURVE ROUTER binds (libzmq lets every client in when no handler is
    bound), stop it before the context terminates.
    """

    def __init__(
        self,
        context: zmq.Context,
        allowed: Mapping[bytes, str],
        log: logging.Logger,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._context = context
        self.allowed = dict(allowed)
        self._log = log
        self._clock = clock
        self._stop = threading.Event()
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="auh-zap", daemon=True)
        self._refused: dict[str, tuple[float, int]] = {}
        self.refusals = 0

    def start(self) -> None:
        """Bind the handler and serve in the background; raises if it cannot bind."""
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            raise self._error

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _run(self) -> None:
        try:
            sock = self._context.socket(zmq.REP)
            sock.setsockopt(zmq.LINGER, 0)
            sock.bind(ZAP_ENDPOINT)
        except BaseException as exc:  # reported by start() in the caller's thread
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            while not self._stop.is_set():
                if not sock.poll(100):
                    continue
                request = sock.recv_multipart()
                reply, key = zap_reply(request, self.allowed)
                sock.send_multipart(reply)
                if reply[2] != b"200":
                    address = request[3].decode(errors="replace") if len(request) > 3 else "?"
                    self._note_refusal(key, address, reply[3].decode())
        finally:
            sock.close(0)

    def _note_refusal(self, key: str, address: str, reason: str) -> None:
        self.refusals += 1
        now = self._clock()
        last, count = self._refused.get(key, (-REFUSAL_LOG_EVERY_S, 0))
        count += 1
        if now - last >= REFUSAL_LOG_EVERY_S:
            self._log.warning(
                "refused client key=%s address=%s: %s; it gets no reply (%d attempt(s) since "
                "last logged)",
                key or "-",
                address,
                reason,
                count,
            )
            self._refused[key] = (now, 0)
        else:
            self._refused[key] = (last, count)
