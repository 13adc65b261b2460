"""`fleet serve --foxglove HOST:PORT`: the fleet live on the Foxglove WebSocket protocol.

The foxglove-sdk's server (its own threads) carries, per vessel, `/VESSEL/fix` (a LocationFix:
the true position, its timestamp the simulated time) and `/VESSEL/geojson` (a GeoJSON
FeatureCollection: the recent track, and the route's waypoints ahead on the row that steers
it), published at PUBLISH_HZ of the wall clock, so that Foxglove's Map panel shows the fleet
with no code of its own. The world never waits for it: a log call only queues the message.
"""

from __future__ import annotations

import json
import math
import time
from collections import deque

import foxglove
from foxglove import channels, messages

from fleet.station.station import waypoints_ahead
from fleet.station.web import Pace

PUBLISH_HZ = 5.0
TRACK_EVERY_S = 1.0  # simulated seconds between a track's points
TRACK_POINTS = 300
COLOURS = {"egoboat": (1.0, 0.55, 0.0), "rescuerunner": (1.0, 1.0, 1.0)}


class FoxgloveError(OSError):
    """The Foxglove server cannot start: the message says where and why."""


class FoxgloveLive:
    def __init__(self, server, address: tuple[str, int]):
        """server: the fleet.apps.serve.Server whose world is published."""
        self.srv, self.run = server, server.run
        self.context = foxglove.Context()
        try:
            self.ws = foxglove.start_server(name=f"fleet {server.sc.name}", host=address[0],
                                            port=address[1], context=self.context)
        except Exception as exc:  # the SDK raises its own error types for a port in use
            raise FoxgloveError(f"foxglove port {address[0]}:{address[1]}: {exc}; give "
                                "another with --foxglove HOST:PORT") from None
        self.port = self.ws.port
        self.fixes = [channels.LocationFixChannel(f"/{vid}/fix", context=self.context)
                      for vid in self.run.ids]
        self.shapes = [channels.GeoJsonChannel(f"/{vid}/geojson", context=self.context)
                       for vid in self.run.ids]
        self.colours = [messages.Color(r=r, g=g, b=b, a=1.0) for r, g, b in
                        (COLOURS.get(v.type, (0.5, 0.8, 1.0)) for v in self.run.vessels)]
        self.tracks = [deque(maxlen=TRACK_POINTS) for _ in self.run.ids]
        self.pace, self.next_track_t = Pace(PUBLISH_HZ), 0.0

    def poll(self, t: float) -> None:
        """Between steps: publish when due."""
        if not self.pace.due(time.monotonic()):
            return
        w = self.run.world
        origin = self.srv.sc.origin_frame()
        lat, lon = origin.to_geodetic(w.eta[:, 0], w.eta[:, 1])
        seconds = math.floor(t)
        stamp = messages.Timestamp(int(seconds), min(int((t - seconds) * 1e9), 999_999_999))
        keep = t >= self.next_track_t
        if keep:
            self.next_track_t = t + TRACK_EVERY_S
        for i in range(len(self.run.ids)):
            la, lo = float(lat[i]), float(lon[i])
            self.fixes[i].log(messages.LocationFix(timestamp=stamp, latitude=la, longitude=lo,
                                                   color=self.colours[i]))
            if keep:
                self.tracks[i].append([lo, la])
            self.shapes[i].log(messages.GeoJson(geojson=json.dumps(self._shape(i, origin))))

    def _shape(self, i: int, origin) -> dict:
        features = []
        if len(self.tracks[i]) >= 2:
            features.append({"type": "Feature", "properties": {"name": "track"},
                             "geometry": {"type": "LineString",
                                          "coordinates": list(self.tracks[i])}})
        ahead = waypoints_ahead(self.srv.endpoints[i].vehicle.nav.rows[0])
        if len(ahead):
            la, lo = origin.to_geodetic(ahead[:, 0], ahead[:, 1])
            points = [[float(b), float(a)] for a, b in zip(la, lo, strict=True)]
            features.append({"type": "Feature", "properties": {"name": "route"},
                             "geometry": {"type": "MultiPoint", "coordinates": points}})
        return {"type": "FeatureCollection", "features": features}

    def close(self) -> None:
        self.ws.stop()
