"""The handlebar a board's motor turns, as the board tests drive it: the motor's direction
(while the pulley is engaged) turns it at the firmware's slew rate between its stops, and
the IR sensor counts pulses of travel, whatever the direction (firmware/core/config.h)."""

from links.board_config import HANDLEBAR_RATE_MDEG_S, MDEG_PER_PULSE, STEERING_LIMIT_DEG


class Handlebar:
    def __init__(self):
        self.deg = 0.0
        self.travel_deg = 0.0

    def advance(self, dt: float, motor: int, engaged: bool = True) -> int:
        """Turn for dt under the motor's direction; the IR pulses since power-up."""
        if engaged:
            before = self.deg
            self.deg = max(-STEERING_LIMIT_DEG, min(STEERING_LIMIT_DEG,
                                                    self.deg + motor * HANDLEBAR_RATE_MDEG_S
                                                    / 1000.0 * dt))
            self.travel_deg += abs(self.deg - before)
        return self.pulses

    @property
    def pulses(self) -> int:
        return int(self.travel_deg * 1000.0 / MDEG_PER_PULSE)
