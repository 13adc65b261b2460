"""The world and everything that runs it."""

from vessels.compiled import configure_cache

configure_cache()
