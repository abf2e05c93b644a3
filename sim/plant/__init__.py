"""``python -m sim.plant``: the simulator's world, vehicle and sonar behind the real devices'
wire protocols, an ArduSub-like autopilot on MAVLink (:mod:`.autopilot`) and a Ping1D on
ping-protocol (:mod:`.ping`), for hardware-in-the-loop runs of B1's hardware backend
(:mod:`.plant` runs them; :mod:`.cli` is the command). Host only: B1 never imports it.
"""
