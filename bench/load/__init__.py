"""``auh-bench load``: many B1 clients against one ``auh-b2``, each with its own obstacle.

``auh-bench load --clients 8 --rate 200 --seconds 60 --json FILE`` starts one ``auh-b2`` on a
free loopback port and ``--clients`` client processes, each with its own DEALER (B1's real link,
:class:`controller_b1.link.B2Link`). Every client says HELLO, waits for a common start time, then
runs RANGES + DECIDE cycles at ``--rate`` Hz for ``--seconds``, each latency taken from the
cycle's intended send time.

Client ``i`` hovers at the origin heading north towards a waypoint 20 m north, with one round
obstacle across its bow: even clients have it on the left (west of the track), odd clients on the
right, each at its own offset and distance (:func:`bench.load.world.obstacle`). So every answer
must turn away from that client's own obstacle (right, heading in (0, 180), for a left obstacle;
left for a right one), and a session that saw another client's sweeps would turn the wrong way.

Checked per client: DECIDEs sent against HEADINGs received that answer them (late ones count,
lost ones are listed), the side of every heading, and the whole heading sequence against a
reference: the same frames served by an in-process :class:`avoider_b2.service.B2Service` with
only that client's session. B2's VmRSS (``/proc/PID/status``) is sampled every second.

The stages, one module each: :mod:`.world` (each client's obstacle and frames, pure),
:mod:`.checks` (the side and reference checks), :mod:`.client` (one client process, run as
``python -m bench.load client``), :mod:`.runner` (the whole run) and :mod:`.report` (goals and
table, pure).
"""
