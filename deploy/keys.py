"""``auh-deploy keys``: the CURVE key pairs of the B1-B2 link, laid out per board.

``auh-deploy keys --out DIR [--board b1|b2|both]`` writes, for each board it makes a pair for,
``NAME.key`` (public, 0644) and ``NAME.key_secret`` (public + secret, 0600) in the format of
``zmq.auth.create_certificates``, and copies each public key to where the *other* board needs it::

    DIR/b1/b1.key_secret      -> B1 /etc/auh/keys/b1.key_secret       B1's own pair
    DIR/b1/b1.key             -> B1 /etc/auh/keys/b1.key
    DIR/b1/b2.key             -> B1 /etc/auh/keys/b2.key              B2's key, pinned by B1
    DIR/b2/b2.key_secret      -> B2 /etc/auh/keys/b2.key_secret       B2's own pair
    DIR/b2/b2.key             -> B2 /etc/auh/keys/b2.key
    DIR/b2/authorized/b1.key  -> B2 /etc/auh/keys/authorized/b1.key   B1's key, allowed by B2

Existing files are never overwritten (a rotation writes into a fresh DIR). Generating one board
only (rotation of that board's pair) writes that board's pair and its public key for the other.
"""

from __future__ import annotations

import datetime
import os
from pathlib import Path

import zmq

KEYS_DIR = "/etc/auh/keys"
"""Where the boards' configs (deploy/config/bN.toml, [security]) look for the key files."""

_OTHER = {"b1": "b2", "b2": "b1"}


class KeysError(RuntimeError):
    """Keys that cannot be written; the message names the file."""


def _certificate(public: bytes, secret: bytes | None, board: str) -> str:
    kind = "Secret" if secret else "Public"
    lines = [
        f"#   ZeroMQ CURVE {kind} Certificate of the AUH board {board}",
        f"#   Generated on {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M:%SZ}"
        " by auh-deploy keys",
    ]
    if secret:
        lines.append("#   SECRET: keep on its board only, mode 0600; never copy it elsewhere.")
    lines += [
        "",
        "metadata",
        f'    board = "{board}"',
        "curve",
        f'    public-key = "{public.decode()}"',
    ]
    if secret:
        lines.append(f'    secret-key = "{secret.decode()}"')
    return "\n".join(lines) + "\n"


def _write_new(path: Path, text: str, mode: int) -> None:
    """Create ``path`` with ``mode`` from the first byte on (no window with looser bits)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    except FileExistsError:
        raise KeysError(f"{path}: exists; write new keys into a fresh --out directory") from None
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(text)
    os.chmod(path, mode)


def targets(board: str) -> list[tuple[str, str, str]]:
    """(file under DIR, board it goes to, path there) for one generated pair."""
    other = _OTHER[board]
    peer_path = f"{other}/{board}.key" if board == "b2" else f"{other}/authorized/{board}.key"
    peer_target = f"{KEYS_DIR}/{board}.key" if board == "b2" else f"{KEYS_DIR}/authorized/b1.key"
    return [
        (f"{board}/{board}.key_secret", board, f"{KEYS_DIR}/{board}.key_secret"),
        (f"{board}/{board}.key", board, f"{KEYS_DIR}/{board}.key"),
        (peer_path, other, peer_target),
    ]


def generate(out: Path, boards: tuple[str, ...]) -> dict[str, bytes]:
    """Make a key pair for each of ``boards`` under ``out``; returns their public keys."""
    made: dict[str, bytes] = {}
    planned = [out / rel for board in boards for rel, _, _ in targets(board)]
    for path in planned:
        if path.exists():
            raise KeysError(f"{path}: exists; write new keys into a fresh --out directory")
    for board in boards:
        public, secret = zmq.curve_keypair()
        secret_file, public_file, peer_file = (out / rel for rel, _, _ in targets(board))
        _write_new(secret_file, _certificate(public, secret, board), 0o600)
        _write_new(public_file, _certificate(public, None, board), 0o644)
        _write_new(peer_file, _certificate(public, None, board), 0o644)
        made[board] = public
    return made


def instructions(out: Path, made: dict[str, bytes]) -> str:
    """What goes where on which board, and what to do next."""
    lines = []
    for board, public in made.items():
        lines.append(f"{board} public key: {public.decode()}")
    for board in ("b1", "b2"):
        rows = [
            (rel, path)
            for made_board in made
            for rel, dest, path in targets(made_board)
            if dest == board
        ]
        if not rows:
            continue
        lines.append(f"on {board} (owner root):")
        for rel, path in rows:
            mode = "0600" if rel.endswith(".key_secret") else "0644"
            lines.append(f"  {out / rel} -> {path} (mode {mode})")
    lines += [
        f"directories: {KEYS_DIR} and {KEYS_DIR}/authorized mode 0755, owner root",
        "then restart: systemctl restart auh-b2 (on b2), systemctl restart auh-b1 (on b1)",
        f"secret files stay on their board only: delete them from {out} once installed",
    ]
    return "\n".join(lines) + "\n"
