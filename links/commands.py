"""What a controller host is asked to do for a boat, with no MAVLink in it: the result of a
command, and what the host sends a boat each control period. links.mavlink and links.bridge
speak in these; fleet.networked.controller (the batch path) needs them without loading pymavlink.
"""

from __future__ import annotations

# A command's result, as MAVLink's MAV_RESULT numbers it (tests/test_mavlink_pymavlink.py
# checks them against pymavlink's).
ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4

# What the host sends a boat each period once its commands are through: setNav from the
# autopilot, setNav from a remote driver's sticks, or nothing (the rider has the boat).
STEER_AUTO, STEER_STICKS, STEER_OFF = "auto", "sticks", "off"


class Outcome:
    """A command's result (ACCEPTED ...), or None while the boat has not confirmed it."""

    def __init__(self, result: int | None = None):
        self.result = result
