"""The AVR images fit the Mega 2560 budget of the firmware issue: flash under 64 KB, static
SRAM (.data + .bss) under 4 KB of its 8 KB, as avr-size reports them."""

import re
import subprocess

import pytest
from conftest import needs_firmware

from fleet.networked.firmware import AVR_IMAGES

FLASH_BUDGET_BYTES = 64 * 1024
SRAM_BUDGET_BYTES = 4 * 1024


@needs_firmware
@pytest.mark.parametrize("role", sorted(AVR_IMAGES))
def test_avr_image_is_within_budget(role):
    out = subprocess.run(["avr-size", "-C", "--mcu=atmega2560", str(AVR_IMAGES[role])],
                         capture_output=True, text=True, check=True).stdout
    flash = int(re.search(r"Program:\s+(\d+) bytes", out).group(1))
    sram = int(re.search(r"Data:\s+(\d+) bytes", out).group(1))
    assert 4000 < flash < FLASH_BUDGET_BYTES, out
    assert 200 < sram < SRAM_BUDGET_BYTES, out
