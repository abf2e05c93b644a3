"""The benchmarks behind ``auh-bench`` (host only, never shipped onto the boards): decision
latency against the loopback floor, VFH+ kernel speed, SIL throughput and footprint, the sim
backend's cost per cycle, fuzzing and load against a live B2, and B2 killed mid-avoidance.

Pure parts (statistics, payloads, pacing, tables, the fuzz mutator and oracle, the load worlds)
take data and clocks as arguments; the shells (:mod:`bench.latency`, :mod:`bench.vfh`,
:mod:`bench.silbench`, :mod:`bench.backend`, :mod:`bench.fuzz.runner`, :mod:`bench.load.runner`,
:mod:`bench.b2kill`) own the processes, sockets and clocks. :mod:`bench.cli` declares every
user-facing option.
"""
