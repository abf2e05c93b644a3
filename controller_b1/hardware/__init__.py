"""The real drivers: a Blue Robotics Ping echo sounder (:mod:`.ping1d`, over ``brping``) and an
ArduSub autopilot over MAVLink (:mod:`.ardusub`, over ``pymavlink``), assembled into B1's
``Backend`` by :mod:`.backend` (``backend = "hardware"``).

The only B1 room that may import the device libraries (``tests/test_imports.py`` holds it to
that); everything here that decides something (:mod:`.frames`, :mod:`.guard`, :mod:`.readings`)
is pure and imports the standard library only, so it is tested without a device.
"""
