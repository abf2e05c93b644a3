"""deploy.armhf_rootfs without the network: which mirror it takes from the host's apt sources,
and how it finds cached .debs and makes the alternatives links."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from deploy_helpers import SOURCE

from deploy import armhf_rootfs as rootfs


def test_mirror_from_a_deb822_sources_file(tmp_path: Path) -> None:
    """GIVEN a deb822 .sources file with a security stanza first, then the main archive
    WHEN the host's bookworm mirror is looked up
    THEN the URI of the stanza whose suites hold "bookworm" itself is returned."""
    sources = tmp_path / "debian.sources"
    sources.write_text(
        "Types: deb\nURIs: http://mirror.example/debian-security\nSuites: bookworm-security\n"
        "Components: main\n\n"
        "Types: deb\n# a comment\nURIs: http://mirror.example/debian\n"
        "Suites: bookworm bookworm-updates\nComponents: main\n"
    )
    assert rootfs.host_mirror([tmp_path]) == "http://mirror.example/debian"


def test_mirror_from_a_one_line_list(tmp_path: Path) -> None:
    """GIVEN a one-line sources.list with options in brackets and a deb-src line
    WHEN looked up THEN the deb line for bookworm gives the URI."""
    sources = tmp_path / "sources.list"
    sources.write_text(
        "deb-src http://src.example/debian bookworm main\n"
        "deb [arch=amd64 signed-by=/k.gpg] http://mirror.example/debian bookworm main # main\n"
    )
    assert rootfs.host_mirror([sources]) == "http://mirror.example/debian"


def test_no_bookworm_mirror_is_none(tmp_path: Path) -> None:
    """GIVEN sources for another suite only WHEN looked up THEN there is no mirror (None)."""
    (tmp_path / "other.list").write_text("deb http://archive.example/ubuntu jammy main\n")
    assert rootfs.host_mirror([tmp_path]) is None


def test_cached_deb_names_carry_the_epoch_as_percent_3a(tmp_path: Path) -> None:
    """GIVEN a cached .deb of a version with an epoch (as apt-get download names it)
    WHEN looked up by name and version
    THEN it is found, and another version of the same package is not."""
    apt = rootfs.PrivateApt(tmp_path, "http://mirror.example/debian")
    deb = apt.debs / "libcrypt1_1%3a4.4.33-2_armhf.deb"
    deb.write_bytes(b"")
    assert apt.deb_path("libcrypt1", "1:4.4.33-2") == deb
    assert apt.deb_path("libcrypt1", "1:4.4.34-1") is None
    assert "-oAPT::Architecture=armhf" in apt.options
    assert apt.status.read_text() == ""


def test_unpack_makes_the_blas_and_lapack_links(tmp_path: Path) -> None:
    """GIVEN a root where libblas3/liblapack3 left their libraries under blas/ and lapack/
    WHEN unpack runs with no .debs
    THEN libblas.so.3 and liblapack.so.3 point there, relative, as update-alternatives would."""
    libdir = tmp_path / "usr/lib/arm-linux-gnueabihf"
    for target in rootfs.ALTERNATIVES.values():
        (libdir / target).parent.mkdir(parents=True, exist_ok=True)
        (libdir / target).write_bytes(b"\x7fELF")
    rootfs.unpack([], tmp_path)
    assert str((libdir / "libblas.so.3").readlink()) == "blas/libblas.so.3"
    assert str((libdir / "liblapack.so.3").readlink()) == "lapack/liblapack.so.3"


def test_unpack_without_the_libraries_says_which_is_missing(tmp_path: Path) -> None:
    """GIVEN a root without the BLAS library WHEN unpack runs THEN it fails naming the file."""
    with pytest.raises(rootfs.RootfsError, match=r"blas/libblas\.so\.3: missing"):
        rootfs.unpack([], tmp_path)


@pytest.mark.parametrize(
    "how", [["-m", "deploy.armhf_rootfs"], ["deploy/armhf_rootfs.py"]], ids=["module", "path"]
)
def test_runs_as_a_module_and_by_path_with_the_standard_library_alone(how: list[str]) -> None:
    """GIVEN the source tree and an interpreter that sees no site-packages (-S: neither this
    project nor its dependencies installed), as a bare python3 on a fresh host
    WHEN the builder is run as ``-m deploy.armhf_rootfs`` and as ``deploy/armhf_rootfs.py``
    THEN both print its usage, naming ROOT, and exit 0."""
    result = subprocess.run(
        [sys.executable, "-S", *how, "--help"],
        cwd=SOURCE,
        env={"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LANG": "C.UTF-8"},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert (result.returncode, result.stderr) == (0, "")
    assert result.stdout.startswith("usage: ")
    assert "directory to unpack the userland into" in result.stdout
    assert rootfs.__doc__ is not None
    assert rootfs.__doc__.splitlines()[0] in " ".join(result.stdout.split())


def test_the_architecture_is_armhf() -> None:
    """GIVEN the builder WHEN its architecture is read THEN it is B1's: Debian armhf, the ARM
    hard-float triplet, run by qemu-arm-static; and the download cache is kept per architecture."""
    arch = rootfs.ARCH
    assert (arch.debian, arch.triplet, arch.qemu) == (
        "armhf",
        "arm-linux-gnueabihf",
        "qemu-arm-static",
    )
    assert rootfs.default_cache().name == "armhf"
