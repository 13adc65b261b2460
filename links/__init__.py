"""Radio links, the network, the Arduino protocol and MAVLink."""

from links.compiled import configure_cache

configure_cache()
