"""The physical boats and their onboard hardware; no I/O."""

from vessels.compiled import configure_cache

configure_cache()
