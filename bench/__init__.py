"""The benchmarks behind ``auh-bench``: decision latency against the loopback floor, VFH+ kernel
speed, SIL throughput and footprint.

Pure parts (statistics, payloads, pacing, tables) take data and clocks as arguments; the shells
(:mod:`bench.latency`, :mod:`bench.vfh`, :mod:`bench.silbench`) own
the processes, sockets and clocks.
"""
