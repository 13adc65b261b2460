"""Radio links, the network, the Arduino protocol and MAVLink."""

from vessels.compiled import configure_cache

configure_cache()
