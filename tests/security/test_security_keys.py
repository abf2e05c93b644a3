"""Key files, the key command, the loopback rule and the allow list, without a running link."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest
import zmq

from avoider_b2.config import B2Config, B2SecurityConfig, with_overrides
from controller_b1.config import B1Config, SecurityConfig, load_config
from deploy import cli as deploy
from deploy import keys
from protocol import security
from protocol.tomlconf import ConfigError

pytestmark = pytest.mark.security


@pytest.fixture
def key_dir(tmp_path: Path) -> Path:
    out = tmp_path / "keys"
    keys.generate(out, ("b1", "b2"))
    return out


def test_keys_command_lays_out_both_boards_and_says_what_goes_where(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN an empty directory
    WHEN `auh-deploy keys --out DIR` runs
    THEN each board gets its own pair (secret 0600, public 0644) plus the other board's public
    key where its config looks for it; the pairs load and match; the printout names every file
    with its destination and mode and both public keys; a second run into the same directory is
    refused without touching the first keys."""
    out = tmp_path / "keys"
    assert deploy.main(["keys", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    files = {str(p.relative_to(out)): p.stat().st_mode & 0o777 for p in out.rglob("*.key*")}
    assert files == {
        "b1/b1.key_secret": 0o600,
        "b1/b1.key": 0o644,
        "b1/b2.key": 0o644,
        "b2/b2.key_secret": 0o600,
        "b2/b2.key": 0o644,
        "b2/authorized/b1.key": 0o644,
    }
    b1_public, b1_secret = security.load_key_pair(out / "b1/b1.key_secret")
    b2_public, _ = security.load_key_pair(out / "b2/b2.key_secret")
    assert zmq.curve_public(b1_secret) == b1_public
    assert security.load_public_key(out / "b1/b2.key") == b2_public
    assert security.load_allowed_keys(out / "b2/authorized") == {b1_public: "b1.key"}
    assert f"b1 public key: {b1_public.decode()}" in printed
    assert f"b2 public key: {b2_public.decode()}" in printed
    for line in (
        f"  {out}/b1/b1.key_secret -> /etc/auh/keys/b1.key_secret (mode 0600)",
        f"  {out}/b1/b2.key -> /etc/auh/keys/b2.key (mode 0644)",
        f"  {out}/b2/b2.key_secret -> /etc/auh/keys/b2.key_secret (mode 0600)",
        f"  {out}/b2/authorized/b1.key -> /etc/auh/keys/authorized/b1.key (mode 0644)",
    ):
        assert line in printed.splitlines()
    before = (out / "b1/b1.key_secret").read_bytes()
    assert deploy.main(["keys", "--out", str(out), "--board", "b1"]) == 1
    assert capsys.readouterr().err == (
        f"auh-deploy: {out}/b1/b1.key_secret: exists; write new keys into a fresh --out directory\n"
    )
    assert (out / "b1/b1.key_secret").read_bytes() == before


def test_rotating_one_board_writes_its_pair_and_its_public_key_for_the_other(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a fresh directory WHEN `auh-deploy keys --board b1` runs THEN only B1's pair and
    its public key for B2's allow list are written, and the printout names only those."""
    out = tmp_path / "rotate"
    assert deploy.main(["keys", "--out", str(out), "--board", "b1"]) == 0
    printed = capsys.readouterr().out
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*.key*")) == [
        "b1/b1.key",
        "b1/b1.key_secret",
        "b2/authorized/b1.key",
    ]
    assert "b2 public key" not in printed
    assert "b2.key_secret" not in printed


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660, 0o644])
def test_a_secret_key_readable_by_others_is_refused_naming_file_and_mode(
    key_dir: Path, mode: int
) -> None:
    """GIVEN B1's secret key file with group or other permission bits
    WHEN loaded THEN it is refused with a message naming the file and its mode."""
    path = key_dir / "b1/b1.key_secret"
    os.chmod(path, mode)
    with pytest.raises(security.KeyFileError) as caught:
        security.load_key_pair(path)
    assert str(caught.value) == (
        f"{path}: secret key file has mode {mode:04o}, readable or writable by group or others; "
        f"refusing it (chmod 600 {path}, and generate a new key pair if others may have read it)"
    )


def test_a_public_key_is_not_a_key_pair_and_a_missing_file_is_named(key_dir: Path) -> None:
    """GIVEN a public certificate where a secret one belongs, and a path with no file
    WHEN loaded as key pairs THEN each is refused naming the file."""
    public = key_dir / "b1/b1.key"
    os.chmod(public, 0o600)
    with pytest.raises(security.KeyFileError, match="no secret-key in it"):
        security.load_key_pair(public)
    with pytest.raises(security.KeyFileError) as caught:
        security.load_key_pair(key_dir / "nope.key_secret")
    assert str(caught.value) == f"{key_dir / 'nope.key_secret'}: no such key file"
    empty = key_dir / "empty"
    empty.mkdir()
    with pytest.raises(security.KeyFileError) as caught:
        security.load_allowed_keys(empty)
    assert str(caught.value) == f"{empty}: no *.key files: B2 would refuse every B1"


def test_the_credential_copy_is_read_when_systemd_provides_one(key_dir: Path) -> None:
    """GIVEN $CREDENTIALS_DIRECTORY holding a file named like the configured secret key
    WHEN the path is resolved THEN that copy is read; without it, the configured path."""
    configured = "/etc/auh/keys/b1.key_secret"
    environ = {security.CREDENTIALS_ENV: str(key_dir / "b1")}
    assert security.resolve_secret_path(configured, environ) == key_dir / "b1/b1.key_secret"
    assert security.resolve_secret_path(configured, {}) == Path(configured)


@pytest.mark.parametrize(
    ("endpoint", "loopback"),
    [
        ("tcp://127.0.0.1:5555", True),
        ("tcp://127.3.2.1:0", True),
        ("tcp://localhost:5555", True),
        ("tcp://[::1]:5555", True),
        ("ipc:///run/auh.sock", True),
        ("tcp://192.168.10.2:5555", False),
        ("tcp://*:5555", False),
        ("tcp://0.0.0.0:5555", False),
        ("tcp://b2.local:5555", False),
    ],
)
def test_only_loopback_endpoints_count_as_loopback(endpoint: str, loopback: bool) -> None:
    """GIVEN an endpoint WHEN classified THEN only addresses that cannot leave the host are
    loopback (a wildcard or a name other than localhost is not)."""
    assert security.is_loopback(endpoint) is loopback


def test_plaintext_off_loopback_is_a_config_error_naming_the_key(tmp_path: Path) -> None:
    """GIVEN plaintext with the boards' LAN addresses, in a B1 file and on B2's command line
    WHEN the configs are built THEN each is refused naming security.mode and the endpoint;
    the defaults of both are CURVE, and plaintext on loopback is accepted."""
    path = tmp_path / "b1.toml"
    path.write_text('connect = "tcp://192.168.10.2:5555"\n[security]\nmode = "plaintext"\n')
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    assert str(caught.value) == (
        f"{path}: top level: security.mode: plaintext is allowed only on loopback, and "
        "connect = 'tcp://192.168.10.2:5555' is not; use security.mode = \"curve\" with keys "
        "from `auh-deploy keys`"
    )
    args = argparse.Namespace(bind="tcp://192.168.10.2:5555", log_level=None, plaintext=True)
    with pytest.raises(ConfigError) as caught:
        with_overrides(B2Config(), args)
    assert str(caught.value) == (
        "command line: security.mode: plaintext is allowed only on loopback, and "
        "bind = 'tcp://192.168.10.2:5555' is not; use security.mode = \"curve\" with keys from "
        "`auh-deploy keys`"
    )
    assert B1Config().security.mode == B2Config().security.mode == "curve"
    assert B2Config().bind == "tcp://127.0.0.1:5555"
    loopback = B1Config(security=SecurityConfig(mode="plaintext"))
    assert loopback.security.mode == "plaintext"
    assert B2Config(security=B2SecurityConfig(mode="plaintext")).bind.startswith("tcp://127.")


def test_the_transport_itself_refuses_plaintext_off_loopback() -> None:
    """GIVEN no CURVE material and a LAN endpoint WHEN a ROUTER or DEALER is made
    THEN it is refused before any socket exists."""
    context = zmq.Context()
    try:
        from protocol.transport import dealer, router

        with pytest.raises(ValueError, match="plaintext is allowed only on loopback"):
            router(context, "tcp://192.0.2.1:5555")
        with pytest.raises(ValueError, match="plaintext is allowed only on loopback"):
            dealer(context, "tcp://192.0.2.1:5555")
    finally:
        context.term()


def test_the_zap_handler_allows_only_listed_curve_keys() -> None:
    """GIVEN an allow list of one key
    WHEN ZAP requests arrive for that key, another key, another mechanism and another domain
    THEN only the listed CURVE key in our domain gets 200 (with its key as user id)."""
    allowed_public, _ = zmq.curve_keypair()
    other_public, _ = zmq.curve_keypair()
    allowed = {allowed_public: "b1.key"}

    def request(key: bytes, mechanism: bytes = b"CURVE", domain: bytes = b"auh") -> list[bytes]:
        raw = zmq.utils.z85.decode(key)
        return [b"1.0", b"7", domain, b"192.0.2.1", b"", mechanism, raw]

    reply, key = security.zap_reply(request(allowed_public), allowed)
    assert (reply[:5], key) == (
        [b"1.0", b"7", b"200", b"OK", allowed_public],
        allowed_public.decode(),
    )
    reply, key = security.zap_reply(request(other_public), allowed)
    assert (reply[2], reply[3], key) == (b"400", b"key not allowed", other_public.decode())
    reply, _ = security.zap_reply(request(allowed_public, mechanism=b"NULL"), allowed)
    assert reply[2] == b"400"
    reply, _ = security.zap_reply(request(allowed_public, domain=b"other"), allowed)
    assert reply[2] == b"400"
    reply, _ = security.zap_reply([b"2.0", b"8"], allowed)
    assert reply[:3] == [b"2.0", b"8", b"500"]


@pytest.mark.slow
@pytest.mark.parametrize("board", ["b1", "b2"])
def test_a_process_given_a_loose_secret_key_exits_2_before_binding_or_connecting(
    key_dir: Path, tmp_path: Path, board: str
) -> None:
    """GIVEN a board's config naming a secret key file with mode 0644
    WHEN auh-b1 or auh-b2 starts THEN it exits 2 with the message naming the file and its mode,
    and never says READY."""
    secret = key_dir / f"{board}/{board}.key_secret"
    os.chmod(secret, 0o644)
    config = tmp_path / f"{board}.toml"
    if board == "b1":
        config.write_text(
            f'[security]\nsecret_key = "{secret}"\nserver_key = "{key_dir / "b1/b2.key"}"\n'
        )
        argv = [sys.executable, "-m", "controller_b1", "--config", str(config)]
        prefix = "auh-b1 ERROR keys: "
    else:
        config.write_text(
            f'[security]\nsecret_key = "{secret}"\nauthorized_dir = "{key_dir / "b2/authorized"}"\n'
        )
        argv = [sys.executable, "-m", "avoider_b2", "--config", str(config)]
        prefix = "auh-b2 ERROR keys: "
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (
        f"{prefix}{secret}: secret key file has mode 0644, readable or writable by group or "
        f"others; refusing it (chmod 600 {secret}, and generate a new key pair if others may "
        "have read it)"
    )
