"""deploy.rootfs without the network: which mirror it takes from the host's apt sources, how it
finds cached .debs and makes the alternatives links, what it knows of each board's architecture,
and that ``deploy.armhf_rootfs`` still builds B1's."""

from __future__ import annotations

import http.server
import os
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import pytest
from deploy_helpers import SOURCE

from deploy import rootfs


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


def test_private_apt_is_for_the_architecture_it_is_given(tmp_path: Path) -> None:
    """GIVEN the arm64 architecture WHEN its private apt is set up THEN apt is told arm64 only,
    and its sources list asks the archive for arm64 packages."""
    apt = rootfs.PrivateApt(tmp_path, "http://mirror.example/debian", rootfs.ARM64)
    assert "-oAPT::Architecture=arm64" in apt.options
    assert "-oAPT::Architectures=arm64" in apt.options
    sources = (apt.base / "etc/sources.list").read_text()
    assert sources.startswith("deb [arch=arm64 signed-by=")


def test_unpack_makes_the_blas_and_lapack_links(tmp_path: Path) -> None:
    """GIVEN a root where libblas3/liblapack3 left their libraries under blas/ and lapack/
    WHEN unpack runs with no .debs
    THEN libblas.so.3 and liblapack.so.3 point there, relative, as update-alternatives would."""
    libdir = tmp_path / "usr/lib/arm-linux-gnueabihf"
    for _, target in rootfs.ARMHF.alternatives:
        (libdir / target).parent.mkdir(parents=True, exist_ok=True)
        (libdir / target).write_bytes(b"\x7fELF")
    rootfs.unpack([], tmp_path)
    assert str((libdir / "libblas.so.3").readlink()) == "blas/libblas.so.3"
    assert str((libdir / "liblapack.so.3").readlink()) == "lapack/liblapack.so.3"


def test_unpack_without_the_libraries_says_which_is_missing(tmp_path: Path) -> None:
    """GIVEN a root without the BLAS library WHEN unpack runs THEN it fails naming the file."""
    with pytest.raises(rootfs.RootfsError, match=r"blas/libblas\.so\.3: missing"):
        rootfs.unpack([], tmp_path)


def test_unpack_for_arm64_makes_no_links(tmp_path: Path) -> None:
    """GIVEN an empty root WHEN unpack runs for arm64 (numpy is PyPI's wheel, no Debian BLAS)
    THEN it needs and makes no alternatives links."""
    rootfs.unpack([], tmp_path, rootfs.ARM64)
    assert list(tmp_path.rglob("*")) == []


@pytest.mark.parametrize(
    "how",
    [
        ["-m", "deploy.rootfs"],
        ["deploy/rootfs.py"],
        ["-m", "deploy.armhf_rootfs"],
        ["deploy/armhf_rootfs.py"],
    ],
    ids=["module", "path", "armhf-module", "armhf-path"],
)
def test_runs_as_a_module_and_by_path_with_the_standard_library_alone(how: list[str]) -> None:
    """GIVEN the source tree and an interpreter that sees no site-packages (-S: neither this
    project nor its dependencies installed), as a bare python3 on a fresh host
    WHEN the builder is run as ``-m deploy.rootfs`` and as ``deploy/rootfs.py``, and under its
    old name ``deploy.armhf_rootfs`` both ways
    THEN each prints its usage, naming ROOT and the architectures, and exits 0."""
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
    assert "--arch {arm64,armhf}" in result.stdout
    assert rootfs.__doc__ is not None
    assert rootfs.__doc__.splitlines()[0] in " ".join(result.stdout.split())


def test_the_default_architecture_is_armhf() -> None:
    """GIVEN the builder WHEN its default architecture is read THEN it is B1's: Debian armhf, the
    ARM hard-float triplet, run by qemu-arm-static, with Debian's msgpack, zmq, numpy and pyserial
    (for the hardware backend's drivers) and no
    wheels from PyPI; and the download cache is kept per architecture."""
    arch = rootfs.ARMHF
    assert (arch.debian, arch.triplet, arch.qemu) == (
        "armhf",
        "arm-linux-gnueabihf",
        "qemu-arm-static",
    )
    assert arch.packages == (
        "python3.11",
        "python3-msgpack",
        "python3-zmq",
        "python3-numpy",
        "python3-serial",
    )
    assert dict(arch.alternatives) == {
        "libblas.so.3": "blas/libblas.so.3",
        "liblapack.so.3": "lapack/liblapack.so.3",
    }
    assert rootfs.default_cache().name == "armhf"
    assert rootfs.ARCHES["armhf"] is arch
    with pytest.raises(rootfs.RootfsError, match="armhf: the board installs no wheels"):
        rootfs.pip_options(arch)


def test_the_b2_architecture_is_arm64_with_pypis_aarch64_wheels() -> None:
    """GIVEN the builder WHEN B2's architecture is read THEN it is Debian arm64, the aarch64
    triplet, run by qemu-aarch64-static, with Debian's python3.11 and B2's libraries as PyPI's
    binary aarch64 wheels for that Python; its cache is its own."""
    arch = rootfs.ARCHES["arm64"]
    assert (arch.debian, arch.triplet, arch.qemu) == (
        "arm64",
        "aarch64-linux-gnu",
        "qemu-aarch64-static",
    )
    assert arch.packages[0] == "python3.11"
    assert arch.alternatives == ()
    assert set(arch.wheels) == {"numba", "numpy", "pyzmq", "msgpack"}
    assert rootfs.default_cache(arch).name == "arm64"
    options = rootfs.pip_options(arch, "3.10")
    assert options[:1] + options[-4:] == [
        "--only-binary=:all:",
        "--python-version",
        "3.10",
        "--implementation",
        "cp",
    ]
    platforms = options[2:-4:2]
    assert options[1:-4:2] == ["--platform"] * len(platforms)
    assert platforms == list(rootfs.manylinux("aarch64", 35))


def test_manylinux_names_every_glibc_down_to_manylinux2014() -> None:
    """GIVEN glibc 2.35 on aarch64 (JetPack 6) WHEN its wheel platforms are listed THEN they run
    from manylinux_2_35 down to manylinux_2_17 and its old name manylinux2014, newest first (pip
    takes a --platform literally, so a wheel tagged only manylinux_2_17 needs its own)."""
    tags = rootfs.manylinux("aarch64", 35)
    assert tags[0] == "manylinux_2_35_aarch64"
    assert tags[-2:] == ("manylinux_2_17_aarch64", "manylinux2014_aarch64")
    assert len(tags) == 35 - 17 + 2
    assert "manylinux_2_28_aarch64" in tags


def test_wheels_in_the_cache_install_with_no_index(tmp_path: Path) -> None:
    """GIVEN a cache whose wheels directory holds the one wheel asked for (a pure one, as pip
    takes it for any platform)
    WHEN it is installed for arm64 into a site directory
    THEN it is installed from the cache, with no index asked (the name exists on no index)."""
    cache = tmp_path / "cache"
    (cache / "wheels").mkdir(parents=True)
    name, dist_info = "auh_cache_probe", "auh_cache_probe-1.0.dist-info"
    with zipfile.ZipFile(cache / "wheels" / f"{name}-1.0-py3-none-any.whl", "w") as wheel:
        wheel.writestr(f"{name}.py", "CACHED = True\n")
        wheel.writestr(
            f"{dist_info}/METADATA", f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n"
        )
        wheel.writestr(
            f"{dist_info}/WHEEL",
            "Wheel-Version: 1.0\nGenerator: test\nRoot-Is-Purelib: true\nTag: py3-none-any\n",
        )
        wheel.writestr(f"{dist_info}/RECORD", "")
    site = tmp_path / "site"
    assert rootfs.install_wheels(site, [name], cache, rootfs.ARM64) == cache / "wheels"
    assert (site / f"{name}.py").read_text() == "CACHED = True\n"
    assert (site / dist_info / "METADATA").is_file()


class QuietHandler(http.server.BaseHTTPRequestHandler):
    """Answers 501 to every GET (it implements no method) without logging it."""

    def log_message(self, format: str, *args: object) -> None:
        pass


def test_an_index_that_answers_is_reachable_one_that_refuses_is_not(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """GIVEN pip's index on a loopback port whose server answers every GET with an error status
    (501), then the same port closed WHEN reachability is checked THEN an answer, even an error,
    counts as reachable (pip then truly found no wheel) and a refused connection does not."""
    server = http.server.HTTPServer(("127.0.0.1", 0), QuietHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    index = f"http://127.0.0.1:{server.server_address[1]}/simple/"
    monkeypatch.setenv("PIP_INDEX_URL", index)
    monkeypatch.delenv("http_proxy", raising=False)
    monkeypatch.delenv("HTTP_PROXY", raising=False)
    try:
        assert rootfs.pypi_reachable(timeout_s=5.0)
    finally:
        server.shutdown()
        server.server_close()
        thread.join()
    assert not rootfs.pypi_reachable(timeout_s=5.0)


_PROBE = """
import fcntl, sys
with open(sys.argv[1], "a") as handle:
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        print("held")
    else:
        print("free")
"""


def test_the_cache_is_held_by_one_build_at_a_time(tmp_path: Path) -> None:
    """GIVEN one process inside cache_lock WHEN another tries the same cache's lock THEN it is
    refused until the first leaves, and then it gets it."""

    def probe() -> str:
        argv = [sys.executable, "-c", _PROBE, str(tmp_path / "cache" / ".lock")]
        return subprocess.run(argv, capture_output=True, text=True, check=True).stdout.strip()

    with rootfs.cache_lock(tmp_path / "cache"):
        inside = probe()
    assert (inside, probe()) == ("held", "free")
