"""The benchmarks behind ``auh-bench``: decision latency against the loopback floor, VFH+ kernel
speed, SIL throughput and footprint.

Pure parts (statistics, payloads, pacing, tables) take data and clocks as arguments; the shells
(:mod:`sim.benchmarks.latency`, :mod:`sim.benchmarks.vfh`, :mod:`sim.benchmarks.silbench`) own
the processes, sockets and clocks.
"""
