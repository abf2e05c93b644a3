"""bench.context: what a figure was measured on."""

from __future__ import annotations

from bench import context

X86 = """processor\t: 0
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC 7B13
flags\t\t: fpu vme de hypervisor lahf_lm
"""
ARM = """processor\t: 0
model name\t: ARMv7 Processor rev 10 (v7l)
Hardware\t: Freescale i.MX6 Quad/DualLite (Device Tree)
"""
ARM_NO_MODEL = """processor\t: 0
Features\t: half thumb fastmult vfp edsp neon
Hardware\t: NVIDIA Jetson Xavier NX
"""


def test_cpu_model_reads_model_name_then_hardware() -> None:
    """GIVEN cpuinfo texts of an x86 VM, an ARMv7 board and an ARM board without a model name
    WHEN the CPU model is read
    THEN it is the model name where there is one, else the Hardware line."""
    assert context.cpu_model(X86) == "AMD EPYC 7B13"
    assert context.cpu_model(ARM) == "ARMv7 Processor rev 10 (v7l)"
    assert context.cpu_model(ARM_NO_MODEL) == "NVIDIA Jetson Xavier NX"


def test_hypervisor_flag_marks_a_virtual_machine() -> None:
    """GIVEN x86 flags with hypervisor and ARM text with no flags line
    WHEN asked whether virtualised THEN yes for the first, no for the second."""
    assert context.virtualized(X86) is True
    assert context.virtualized(ARM) is False


def test_capture_names_cpu_cores_pinning_python_and_libraries() -> None:
    """GIVEN this machine WHEN the context is captured with a pinning
    THEN it carries the CPU model, core count, that pinning and a version for every library."""
    pinning = {"mode": "same", "server_cpus": [1], "client_cpus": [1]}
    out = context.capture(pinning)
    assert out["pinning"] == pinning
    assert isinstance(out["cpu_model"], str) and out["cpu_model"]
    assert isinstance(out["cpu_count"], int) and out["cpu_count"] >= 1
    assert set(out["versions"]) == {"numpy", "numba", "pyzmq", "libzmq", "msgpack", "psutil"}
    assert all(isinstance(v, str) and v[0].isdigit() for v in out["versions"].values())
    assert out["python"].count(".") == 2
