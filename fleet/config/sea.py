"""The sea's scenario section (environment): a constant current, wind with gusts, irregular
waves; fleet.sim.environment builds the sea from it."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from fleet.schema import Strict


class Current(Strict):
    speed_mps: float = Field(0.0, ge=0, le=5, description="speed of a constant current")
    direction_deg: float = Field(0.0, description="direction the water flows toward, from north")


class Wind(Strict):
    speed_mps: float = Field(0.0, ge=0, le=60, description="mean wind speed at 10 m")
    direction_deg: float = Field(0.0, description="where the wind comes from, from north (as "
                                 "weather reports and ArduPilot's SIM_WIND_DIR give it)")
    gusts: Literal["npd", "none"] = Field(
        "npd", description="npd: gusts along the mean wind from the NPD (Froya) spectrum of "
        "ISO 19901-1; none: a steady wind")
    components: int = Field(64, ge=1, le=1000, description="sinusoids the gusts are summed of")


class Waves(Strict):
    significant_height_m: float = Field(0.0, ge=0, le=20, description="H_s; 0: calm water")
    peak_period_s: float = Field(6.0, ge=1, le=30, description="T_p of the spectrum")
    direction_deg: float = Field(0.0, description="where the waves come from, from north")
    spectrum: Literal["jonswap", "pierson_moskowitz"] = Field(
        "jonswap", description="the spectrum's shape")
    gamma: float = Field(3.3, ge=1, le=10, description="JONSWAP peak enhancement")
    spreading_s: float | None = Field(
        10.0, ge=0.5, le=100, description="cos-2s directional spreading exponent (larger is "
        "narrower); null: long-crested")
    components: int = Field(32, ge=1, le=500, description="wave components (one direction "
                            "each)")

    @model_validator(mode="after")
    def _can_stand(self) -> Waves:
        wavelength = 9.81 * self.peak_period_s**2 / (2 * math.pi)
        if self.significant_height_m > wavelength / 7:
            raise ValueError(
                f"waves of {self.significant_height_m:g} m at a {self.peak_period_s:g} s peak "
                f"period would break: H_s must stay below 1/7 of the peak wavelength "
                f"({wavelength:.1f} m)")
        return self


class Environment(Strict):
    current: Current = Field(Current(), description="a constant current")
    wind: Wind = Field(Wind(), description="the mean wind and its gusts")
    waves: Waves = Field(Waves(), description="irregular waves, long- or short-crested")


def current_ned(env: Environment) -> tuple[float, float]:
    d = math.radians(env.current.direction_deg)
    return (env.current.speed_mps * math.cos(d), env.current.speed_mps * math.sin(d))


# -- loading with located errors --------------------------------------------------------------
