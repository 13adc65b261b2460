"""What an inbound MAVLink message must be before any handler of links.mavlink reads it, in
one place: every float field finite (NaN only where MAVLink lets it mean "leave this as it
is"), and every point a vessel would be sent to on the globe. A message that is not is
refused whole: counted, answered as a refusal where the protocol has an answer, never acted
on."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as M

from links.geodesy import on_globe

FLOAT_TYPES = ("float", "double")
_PARAMS = {f"param{k}" for k in range(1, 8)}

# The float fields where NaN is MAVLink's "unchanged" (never infinity): a command's params
# (their handlers check each they read), a mission item's, a position target's masked fields,
# and PARAM_SET's value, which is answered with the value kept, as ArduPilot answers a value
# it will not take.
NAN_ALLOWED = {
    "COMMAND_LONG": _PARAMS,
    "COMMAND_INT": {"param1", "param2", "param3", "param4", "z"},
    "MISSION_ITEM": {"param1", "param2", "param3", "param4", "x", "y", "z"},  # a point only
    "MISSION_ITEM_INT": {"param1", "param2", "param3", "param4", "z"},  # where the item has one
    "SET_POSITION_TARGET_GLOBAL_INT": {"alt", "vx", "vy", "vz", "afx", "afy", "afz", "yaw",
                                       "yaw_rate"},
    "PARAM_SET": {"param_value"},
}
GUIDED_ITEM = 2  # MISSION_ITEM(_INT).current: "a guided go-to", not a mission item


def item_point(msg) -> tuple[float, float]:
    """A MISSION_ITEM's or MISSION_ITEM_INT's point, in degrees."""
    if msg.get_type() == "MISSION_ITEM_INT":
        return msg.x / 1e7, msg.y / 1e7
    return msg.x, msg.y


def refusal(msg) -> str | None:
    """Why msg may not reach its handler (None: it may)."""
    kind = msg.get_type()
    free = NAN_ALLOWED.get(kind, ())
    for name, ftype in zip(msg.fieldnames, msg.fieldtypes, strict=True):
        if ftype not in FLOAT_TYPES:
            continue
        value = getattr(msg, name)
        for v in value if isinstance(value, list) else (value,):
            if math.isinf(v) or (math.isnan(v) and name not in free):
                return f"{kind}.{name} is {v}"
    if kind in ("MISSION_ITEM", "MISSION_ITEM_INT") and msg.current == GUIDED_ITEM \
            and msg.mission_type == M.MAV_MISSION_TYPE_MISSION \
            and not on_globe(*item_point(msg)):
        return f"{kind}: a guided go-to to {item_point(msg)}, off the globe"
    return None
