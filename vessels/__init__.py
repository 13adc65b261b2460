"""The physical boats and their onboard hardware; no I/O."""

from links.compiled import configure_cache

configure_cache()
