"""Build a Debian bookworm armhf userland that runs B1 under qemu-user, on any Debian-like host.

B1 runs on an i.MX6Q (ARMv7) with Debian's armhf ``python3.11``, ``python3-msgpack`` (1.0.3) and
``python3-zmq`` (24.0.1). This script downloads exactly those packages (and ``python3-numpy``
1.24.2 for the simulator backend) with the libraries they depend on, unpacks them into ROOT, and
then::

    qemu-arm-static -L ROOT ROOT/usr/bin/python3.11 ...

runs that interpreter with no binfmt, no chroot and no root rights. apt works in a private state
directory (its own sources list, an empty dpkg status, ``APT::Architecture=armhf``), so the host's
package database is never read or touched. Downloaded .debs are cached (default
``${XDG_CACHE_HOME:-~/.cache}/auh-ccpp/armhf``) and reused on the next run.

The archive is the Debian mirror the host's own apt sources use (``--mirror`` overrides it), and
the Release files are checked against the host's ``debian-archive-keyring``.

Usage: ``python3 -m deploy.armhf_rootfs ROOT [--cache DIR] [--mirror URL]``, or by path,
``python3 deploy/armhf_rootfs.py ROOT ...``, with a bare ``python3`` that has not installed this
project: the module imports only the standard library, so keep it that way.

What the code needs to know of the architecture is in one place, :data:`ARCH`.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Architecture:
    """A Debian architecture as the userland needs it."""

    debian: str
    """Debian's name of it (apt's ``APT::Architecture``, the .debs' suffix)."""
    triplet: str
    """Its multiarch triplet: the shared libraries live in usr/lib/TRIPLET."""
    qemu: str
    """The qemu-user binary that runs its programs."""


ARCH = Architecture(debian="armhf", triplet="arm-linux-gnueabihf", qemu="qemu-arm-static")
"""B1's: the i.MX6Q is an ARMv7 with hard float."""
SUITE = "bookworm"
PACKAGES = ("python3.11", "python3-msgpack", "python3-zmq", "python3-numpy")
KEYRING = Path("/usr/share/keyrings/debian-archive-keyring.gpg")
SOURCE_DIRS = (Path("/etc/apt/sources.list"), Path("/etc/apt/sources.list.d"))

ALTERNATIVES = {
    # dpkg -x runs no maintainer scripts, so update-alternatives never makes these two links.
    "libblas.so.3": "blas/libblas.so.3",
    "liblapack.so.3": "lapack/liblapack.so.3",
}
"""Links under usr/lib/TRIPLET that numpy loads, and what they point to."""


class RootfsError(RuntimeError):
    """The userland cannot be built; the message says which step failed and why."""


class ArchiveUnreachable(RootfsError):
    """The Debian archive could not be reached and nothing usable is cached."""


def default_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "auh-ccpp" / ARCH.debian


def _deb822_mirrors(text: str) -> Iterable[tuple[str, list[str]]]:
    """(URI, suites) of each deb stanza in a deb822 ``.sources`` file."""
    for stanza in re.split(r"\n\s*\n", text):
        fields: dict[str, str] = {}
        for line in stanza.splitlines():
            if line.startswith("#") or ":" not in line or line[:1].isspace():
                continue
            key, _, value = line.partition(":")
            fields[key.strip().lower()] = value.strip()
        if "deb" in fields.get("types", "").split() and fields.get("enabled", "yes") != "no":
            for uri in fields.get("uris", "").split():
                yield uri, fields.get("suites", "").split()


def _one_line_mirrors(text: str) -> Iterable[tuple[str, list[str]]]:
    """(URI, [suite]) of each ``deb`` line of a one-line-style ``.list`` file."""
    for line in text.splitlines():
        words = re.sub(r"\[[^]]*\]", " ", line.split("#", 1)[0]).split()
        if len(words) >= 3 and words[0] == "deb":
            yield words[1], [words[2]]


def host_mirror(paths: Sequence[Path] = SOURCE_DIRS) -> str | None:
    """The URI the host's apt sources use for Debian's ``bookworm`` suite, if any."""
    files: list[Path] = []
    for path in paths:
        if path.is_dir():
            files += sorted(p for p in path.iterdir() if p.suffix in (".list", ".sources"))
        elif path.is_file():
            files.append(path)
    for file in files:
        text = file.read_text(errors="replace")
        entries = _deb822_mirrors(text) if file.suffix == ".sources" else _one_line_mirrors(text)
        for uri, suites in entries:
            if SUITE in suites:
                return uri
    return None


class PrivateApt:
    """apt-get with its own sources, lists, cache and an empty dpkg status, for ARCH only."""

    def __init__(self, cache: Path, mirror: str) -> None:
        self.base = cache / "apt"
        self.debs = cache / "debs"
        etc = self.base / "etc"
        for directory in (
            etc / "sources.list.d",
            etc / "preferences.d",
            etc / "apt.conf.d",
            self.base / "state" / "lists" / "partial",
            self.base / "cache" / "archives" / "partial",
            self.debs,
        ):
            directory.mkdir(parents=True, exist_ok=True)
        (etc / "sources.list").write_text(
            f"deb [arch={ARCH.debian} signed-by={KEYRING}] {mirror} {SUITE} main\n"
        )
        self.status = self.base / "state" / "status"
        self.status.write_text("")
        self.options = [
            f"-oAPT::Architecture={ARCH.debian}",
            f"-oAPT::Architectures={ARCH.debian}",
            f"-oDir::Etc={etc}",
            f"-oDir::Etc::sourcelist={etc / 'sources.list'}",
            f"-oDir::Etc::sourceparts={etc / 'sources.list.d'}",
            f"-oDir::State={self.base / 'state'}",
            f"-oDir::State::status={self.status}",
            f"-oDir::Cache={self.base / 'cache'}",
            "-oDebug::NoLocking=1",
            "-oAcquire::Languages=none",
            "-oAPT::Install-Recommends=false",
        ]
        if os.geteuid() == 0:
            # The cache may sit under a home directory that apt's unprivileged _apt user cannot
            # enter; downloads into our own private directories need no privilege separation.
            self.options.append("-oAPT::Sandbox::User=root")

    def run(self, args: Sequence[str], cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["apt-get", *self.options, *args],
            cwd=cwd,
            capture_output=True,
            text=True,
            check=False,
            env=dict(os.environ, LC_ALL="C"),
        )

    def update(self) -> None:
        """Fetch the ARCH package lists; with old lists on disk a failed fetch only warns."""
        result = self.run(["update"])
        failed = result.returncode != 0 or re.search(
            r"^(W|E): Failed to fetch", result.stderr, re.M
        )
        if not failed:
            return
        have_lists = any((self.base / "state" / "lists").glob("*_Packages*"))
        message = f"apt-get update failed: {result.stderr.strip()[-600:]}"
        if not have_lists:
            raise ArchiveUnreachable(message)
        print(f"armhf_rootfs: {message}; using the cached package lists", file=sys.stderr)

    def resolve(self, packages: Sequence[str]) -> list[tuple[str, str]]:
        """(name, version) of every package an install of ``packages`` needs, dependencies
        included (a simulated install against the empty status)."""
        result = self.run(["--simulate", "install", *packages])
        if result.returncode != 0:
            raise RootfsError(f"cannot resolve {' '.join(packages)}: {result.stderr.strip()}")
        found = re.findall(r"^Inst (\S+) \((\S+) ", result.stdout, re.M)
        if not found:
            raise RootfsError(f"apt resolved nothing for {' '.join(packages)}:\n{result.stdout}")
        return sorted(found)

    def deb_path(self, name: str, version: str) -> Path | None:
        """The cached .deb of ``name`` ``version``, if it was downloaded before."""
        # apt-get download names a file NAME_VERSION_ARCH.deb with the epoch colon as "%3a".
        quoted = version.replace(":", "%3a")
        matches = sorted(self.debs.glob(f"{name}_{quoted}_*.deb"))
        return matches[0] if matches else None

    def download(self, wanted: Sequence[tuple[str, str]]) -> list[Path]:
        """The .debs of ``wanted``, downloading (``apt-get download``) those not yet cached."""
        missing = [
            f"{name}={version}" for name, version in wanted if not self.deb_path(name, version)
        ]
        if missing:
            result = self.run(["download", *missing], cwd=self.debs)
            if result.returncode != 0:
                raise ArchiveUnreachable(f"apt-get download failed: {result.stderr.strip()[-600:]}")
        paths = []
        for name, version in wanted:
            path = self.deb_path(name, version)
            if path is None:
                raise RootfsError(f"{name} {version}: not in {self.debs} after download")
            paths.append(path)
        return paths


def unpack(debs: Sequence[Path], root: Path) -> None:
    """``dpkg -x`` every .deb into ``root`` (no maintainer scripts run), then make the
    alternatives links they would have made."""
    root.mkdir(parents=True, exist_ok=True)
    for deb in debs:
        result = subprocess.run(["dpkg", "-x", str(deb), str(root)], capture_output=True, text=True)
        if result.returncode != 0:
            raise RootfsError(f"dpkg -x {deb.name}: {result.stderr.strip()}")
    libdir = root / "usr" / "lib" / ARCH.triplet
    for link, target in ALTERNATIVES.items():
        if not (libdir / target).exists():
            raise RootfsError(f"{libdir / target}: missing, cannot link {link}")
        path = libdir / link
        if path.is_symlink() or path.exists():
            path.unlink()
        path.symlink_to(target)


def build_rootfs(
    root: Path,
    cache: Path | None = None,
    mirror: str | None = None,
    packages: Sequence[str] = PACKAGES,
) -> list[Path]:
    """Download (or reuse) the ARCH .debs of ``packages`` and unpack them into ``root``.

    Returns the .debs used. Raises :class:`ArchiveUnreachable` when the archive cannot be reached
    and the cache cannot stand in for it, :class:`RootfsError` for anything else.
    """
    if not KEYRING.is_file():
        raise RootfsError(f"{KEYRING}: missing (install the debian-archive-keyring package)")
    mirror = mirror or os.environ.get("AUH_DEBIAN_MIRROR") or host_mirror()
    if not mirror:
        raise RootfsError(
            f"no Debian {SUITE} mirror in the host's apt sources: pass --mirror URL "
            "(or set AUH_DEBIAN_MIRROR)"
        )
    apt = PrivateApt(cache or default_cache(), mirror)
    apt.update()
    debs = apt.download(apt.resolve(packages))
    unpack(debs, root)
    return debs


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="directory to unpack the userland into")
    parser.add_argument("--cache", type=Path, help=f"download cache (default {default_cache()})")
    parser.add_argument("--mirror", help="Debian archive URL (default: the host's apt sources)")
    args = parser.parse_args(argv)
    try:
        debs = build_rootfs(args.root, args.cache, args.mirror)
    except RootfsError as exc:
        print(f"armhf_rootfs: {exc}", file=sys.stderr)
        return 1
    print(f"unpacked {len(debs)} packages into {args.root}")
    print(f"run: {ARCH.qemu} -L {args.root} {args.root}/usr/bin/python3.11")
    return 0


if __name__ == "__main__":
    sys.exit(main())
