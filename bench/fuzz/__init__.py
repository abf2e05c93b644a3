"""``auh-bench fuzz``: random and mutated frames against a live ``auh-b2``, with a good client.

``auh-bench fuzz --frames 100000 --seed 1 --json FILE`` starts one ``auh-b2`` on a free
loopback port and then (:func:`bench.fuzz.runner.run`):

1. starts the good client in its own process: B1's real link, HELLO then RANGES + DECIDE at
   ``--rate`` Hz, each latency taken from its intended send time, for the whole run;
2. after a quiet lead (``--quiet-seconds``) the fuzzer sends ``--frames`` frames from one
   DEALER in bursts of ``--burst-seconds`` with pauses as long: mutated valid frames (bit
   flips, truncation, type swaps, huge integers, NaN/inf, wrong array lengths, unknown keys,
   nested maps...), random bytes and multi-part messages, and checks every reply against what
   :func:`protocol.decode` says of the same frame (an attributable frame must get an ERROR
   answering its seq, with the decoder's code and message). The good client's cycles due
   inside a burst are its "under fuzz" figures, the others its "quiet" ones: both come from
   the same minutes of a shared machine;
3. sends the malicious sizes (:func:`bench.fuzz.malicious.malicious_frames`, and frames over
   libzmq's 1 MiB MAXMSGSIZE, which disconnect the sender) and reads B2's VmRSS / VmHWM from
   ``/proc/PID/status`` before and after;
4. checks B2 is alive and still answers HELLO and DECIDE on a fresh connection.

The fuzzer keeps at most :data:`bench.fuzz.campaign.WINDOW` replies outstanding, below the
link's send high-water mark, so a reply is never dropped by B2's ROUTER for want of room: a
missing reply is B2's.

The stages, one module each: :mod:`.mutator` (seed frames and seeded mutations, pure),
:mod:`.oracle` (the reply each frame must get, pure), :mod:`.malicious` (the malicious sizes),
:mod:`.campaign` (the fuzzing DEALER), :mod:`.good` (the good client and the final probe),
:mod:`.runner` (the whole run) and :mod:`.report` (goals and table, pure).
``python -m bench.fuzz good ENDPOINT`` is the good client's process, which the runner spawns.
"""
