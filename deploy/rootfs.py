"""Build a Debian bookworm userland for a board's architecture that runs under qemu-user.

B1 runs on an i.MX6Q (ARMv7, Debian ``armhf``) with Debian's ``python3.11``, ``python3-msgpack``
(1.0.3) and ``python3-zmq`` (24.0.1); its userland is exactly those packages (and
``python3-numpy`` 1.24.2 for the simulator backend). B2 runs on a Jetson (``arm64``); its userland
is Debian's ``python3.11`` alone, and :func:`install_wheels` puts PyPI's aarch64 wheels (numba,
numpy, pyzmq, msgpack) into a site directory for it, since Debian's numba is not the one the board
gets. The .debs come with the libraries they depend on, are unpacked into ROOT, and then::

    qemu-arm-static -L ROOT ROOT/usr/bin/python3.11 ...       # armhf
    qemu-aarch64-static -L ROOT ROOT/usr/bin/python3.11 ...   # arm64

runs that interpreter with no binfmt, no chroot and no root rights. apt works in a private state
directory (its own sources list, an empty dpkg status, ``APT::Architecture=ARCH``), so the host's
package database is never read or touched. Downloaded .debs and wheels are cached per
architecture (default ``${XDG_CACHE_HOME:-~/.cache}/auh-ccpp/ARCH``) and reused on the next run.

The archive is the Debian mirror the host's own apt sources use (``--mirror`` overrides it), and
the Release files are checked against the host's ``debian-archive-keyring``.

Usage: ``python3 -m deploy.rootfs ROOT [--arch armhf|arm64] [--cache DIR] [--mirror URL]
[--site DIR]``, or by path, ``python3 deploy/rootfs.py ROOT ...``, with a bare ``python3`` that
has not installed this project: the module imports only the standard library, so keep it that
way (only ``--site`` needs a pip, the running interpreter's).

What the code needs to know of an architecture is in one place, :data:`ARCHES`.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import os
import re
import subprocess
import sys
import urllib.error
import urllib.request
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Architecture:
    """A Debian architecture as a board's userland needs it."""

    debian: str
    """Debian's name of it (apt's ``APT::Architecture``, the .debs' suffix)."""
    triplet: str
    """Its multiarch triplet: the shared libraries live in usr/lib/TRIPLET."""
    qemu: str
    """The qemu-user binary that runs its programs."""
    packages: tuple[str, ...]
    """The Debian packages of the board's userland (apt adds what they depend on)."""
    alternatives: tuple[tuple[str, str], ...] = ()
    """Links under usr/lib/TRIPLET that a package loads, and what they point to: dpkg -x runs
    no maintainer scripts, so update-alternatives never makes them."""
    wheel_platforms: tuple[str, ...] = ()
    """The PyPI platform tags of the wheels the board installs from PyPI, if it installs any."""
    wheels: tuple[str, ...] = ()
    """What the board installs from PyPI, the default of :func:`install_wheels`."""


def manylinux(machine: str, glibc_minor: int) -> tuple[str, ...]:
    """The platform tags of the wheels that run on ``machine`` with glibc 2.GLIBC_MINOR, newest
    first. pip takes each ``--platform`` literally, so every older manylinux must be named too."""
    newer = tuple(f"manylinux_2_{minor}_{machine}" for minor in range(glibc_minor, 16, -1))
    return (*newer, f"manylinux2014_{machine}")


ARMHF = Architecture(
    debian="armhf",
    triplet="arm-linux-gnueabihf",
    qemu="qemu-arm-static",
    packages=("python3.11", "python3-msgpack", "python3-zmq", "python3-numpy", "python3-serial"),
    alternatives=(
        ("libblas.so.3", "blas/libblas.so.3"),
        ("liblapack.so.3", "lapack/liblapack.so.3"),
    ),
)
"""B1's: the i.MX6Q is an ARMv7 with hard float, and B1's libraries come from Debian."""
ARM64 = Architecture(
    debian="arm64",
    triplet="aarch64-linux-gnu",
    qemu="qemu-aarch64-static",
    # numba's and llvmlite's wheels link libstdc++ from the system; python3.11 does not need it.
    packages=("python3.11", "libstdc++6"),
    # JetPack 6 is Ubuntu 22.04 (glibc 2.35) and bookworm has 2.36: what runs on the Jetson
    # runs in this userland, and pip on the Jetson would take the same wheels.
    wheel_platforms=manylinux("aarch64", 35),
    wheels=("numba", "numpy", "pyzmq", "msgpack"),
)
"""B2's: the Jetson is aarch64; numba and numpy are PyPI's wheels, as on the board."""
ARCHES = {arch.debian: arch for arch in (ARMHF, ARM64)}
SUITE = "bookworm"
PYTHON_VERSION = "3.11"
"""The ``python3.11`` of SUITE: what the wheels are chosen for."""
PYPI = "https://pypi.org/simple/"
KEYRING = Path("/usr/share/keyrings/debian-archive-keyring.gpg")
SOURCE_DIRS = (Path("/etc/apt/sources.list"), Path("/etc/apt/sources.list.d"))


class RootfsError(RuntimeError):
    """The userland cannot be built; the message says which step failed and why."""


class ArchiveUnreachable(RootfsError):
    """The Debian archive could not be reached and nothing usable is cached."""


@contextlib.contextmanager
def cache_lock(cache: Path) -> Iterator[None]:
    """Hold ``cache`` for this process alone while apt or pip writes into it.

    apt runs with ``Debug::NoLocking`` (its own locks are for the host's database, which it never
    touches here), so two builds at once (two deploys, or two test workers) would overwrite each
    other's lists and half-downloaded .debs. The second waits for the first and then finds what
    the first cached.
    """
    cache.mkdir(parents=True, exist_ok=True)
    with (cache / ".lock").open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def default_cache(arch: Architecture = ARMHF) -> Path:
    """Where ``arch``'s .debs and wheels are kept between runs."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "auh-ccpp" / arch.debian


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
    """apt-get with its own sources, lists, cache and an empty dpkg status, for ``arch`` only."""

    def __init__(self, cache: Path, mirror: str, arch: Architecture = ARMHF) -> None:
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
            f"deb [arch={arch.debian} signed-by={KEYRING}] {mirror} {SUITE} main\n"
        )
        self.status = self.base / "state" / "status"
        self.status.write_text("")
        self.options = [
            f"-oAPT::Architecture={arch.debian}",
            f"-oAPT::Architectures={arch.debian}",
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
        """Fetch the package lists; with old lists on disk a failed fetch only warns."""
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
        print(f"rootfs: {message}; using the cached package lists", file=sys.stderr)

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


def unpack(debs: Sequence[Path], root: Path, arch: Architecture = ARMHF) -> None:
    """``dpkg -x`` every .deb into ``root`` (no maintainer scripts run), then make ``arch``'s
    alternatives links they would have made."""
    root.mkdir(parents=True, exist_ok=True)
    for deb in debs:
        result = subprocess.run(["dpkg", "-x", str(deb), str(root)], capture_output=True, text=True)
        if result.returncode != 0:
            raise RootfsError(f"dpkg -x {deb.name}: {result.stderr.strip()}")
    libdir = root / "usr" / "lib" / arch.triplet
    for link, target in arch.alternatives:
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
    packages: Sequence[str] | None = None,
    arch: Architecture = ARMHF,
) -> list[Path]:
    """Download (or reuse) the ``arch`` .debs of ``packages`` (default: the architecture's) and
    unpack them into ``root``.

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
    cache = cache or default_cache(arch)
    with cache_lock(cache):
        apt = PrivateApt(cache, mirror, arch)
        apt.update()
        debs = apt.download(apt.resolve(packages or arch.packages))
    unpack(debs, root, arch)
    return debs


def pip_options(arch: Architecture, python_version: str = PYTHON_VERSION) -> list[str]:
    """What makes pip choose ``arch``'s binary wheels for CPython ``python_version``."""
    if not arch.wheel_platforms:
        raise RootfsError(f"{arch.debian}: the board installs no wheels from PyPI")
    return [
        "--only-binary=:all:",
        *(option for tag in arch.wheel_platforms for option in ("--platform", tag)),
        "--python-version",
        python_version,
        "--implementation",
        "cp",
    ]


def _pip(args: Sequence[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pip", "--disable-pip-version-check", *args],
        capture_output=True,
        text=True,
        check=False,
    )


def pypi_reachable(timeout_s: float = 10.0) -> bool:
    """Whether the index pip uses (``$PIP_INDEX_URL``, else PyPI) answers: offline, pip only
    says it found no matching distribution, as it does for a requirement that has none."""
    index = os.environ.get("PIP_INDEX_URL") or PYPI
    try:
        with urllib.request.urlopen(index.rstrip("/") + "/pip/", timeout=timeout_s):
            return True
    except urllib.error.HTTPError:
        return True
    except (OSError, ValueError):
        return False


def install_wheels(
    site: Path,
    requirements: Sequence[str] | None = None,
    cache: Path | None = None,
    arch: Architecture = ARM64,
) -> Path:
    """Install ``requirements`` (default: the architecture's wheels; a local wheel may carry
    extras, ``path.whl[b2]``) with what they depend on into ``site``, as ``arch``'s binary
    wheels for the userland's Python. Returns the wheel cache.

    The wheels come from the cache (``CACHE/wheels``) with no index at all; only when that
    cannot satisfy ``requirements`` does pip download the missing ones from PyPI into the cache.
    Raises :class:`ArchiveUnreachable` when PyPI cannot be reached for them, :class:`RootfsError`
    when pip fails otherwise (a requirement with no such wheel, for one).
    """
    wanted = list(requirements or arch.wheels)
    cache = cache or default_cache(arch)
    with cache_lock(cache):
        return _install_wheels(site, wanted, cache / "wheels", arch)


def _install_wheels(site: Path, wanted: list[str], wheels: Path, arch: Architecture) -> Path:
    wheels.mkdir(parents=True, exist_ok=True)
    target = ["--target", str(site), "--no-compile", *pip_options(arch)]
    offline = ["install", "--quiet", "--no-index", "--find-links", str(wheels), *target, *wanted]
    if _pip(offline).returncode == 0:
        return wheels
    fetched = _pip(["download", "--quiet", "--dest", str(wheels), *pip_options(arch), *wanted])
    # A local wheel given as a requirement is copied into the cache too; it is not PyPI's.
    for requirement in wanted:
        local = Path(requirement.split("[", 1)[0])
        if local.suffix == ".whl" and local.is_file():
            (wheels / local.name).unlink(missing_ok=True)
    if fetched.returncode != 0:
        error = RootfsError if pypi_reachable() else ArchiveUnreachable
        raise error(f"pip download failed: {fetched.stderr.strip()[-600:]}")
    result = _pip(offline)
    if result.returncode != 0:
        raise RootfsError(f"pip install --target {site} failed: {result.stderr.strip()[-600:]}")
    return wheels


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="directory to unpack the userland into")
    parser.add_argument(
        "--arch", choices=sorted(ARCHES), default=ARMHF.debian, help="Debian architecture"
    )
    parser.add_argument("--cache", type=Path, help="download cache (default: per architecture)")
    parser.add_argument("--mirror", help="Debian archive URL (default: the host's apt sources)")
    parser.add_argument(
        "--site", type=Path, help="also install the architecture's PyPI wheels into this directory"
    )
    args = parser.parse_args(argv)
    arch = ARCHES[args.arch]
    try:
        debs = build_rootfs(args.root, args.cache, args.mirror, arch=arch)
        if args.site is not None:
            install_wheels(args.site, cache=args.cache, arch=arch)
    except RootfsError as exc:
        print(f"rootfs: {exc}", file=sys.stderr)
        return 1
    print(f"unpacked {len(debs)} {arch.debian} packages into {args.root}")
    path = f"PYTHONPATH={args.site} " if args.site is not None else ""
    print(f"run: {path}{arch.qemu} -L {args.root} {args.root}/usr/bin/python{PYTHON_VERSION}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
