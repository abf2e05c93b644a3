"""B1, the vehicle controller (i.MX6Q, ARMv7): waypoints, motion, sonar sweeps and the failsafe.

Imports only the standard library, ``msgpack`` and ``pyzmq`` (through :mod:`protocol`).
"""
