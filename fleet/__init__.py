"""The world and everything that runs it."""

from links.compiled import configure_cache

configure_cache()
