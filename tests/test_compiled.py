"""The compiled code's switches (links.compiled): the leaves compiled as plain njit functions
(FLEET_NUMBA_NRT=1, should a numba release drop the undocumented _nrt=False) give the same
outputs, byte for byte; the bounds-checked tier does check bounds."""

import numba
import numpy as np
import pytest
from compiled_runs import assert_same_outputs, run_in_process, without_plots

from vessels.onboard import ROLE_RR, Boards, board_handle
from vessels.sensors import SensorSettings


def test_leaves_with_reference_counting_give_identical_outputs(tmp_path):
    path = without_plots("loss_study.yaml", tmp_path)
    run_in_process(path, tmp_path / "leaves", 20.0)
    run_in_process(path, tmp_path / "plain_njit", 20.0, FLEET_NUMBA_NRT="1")
    assert_same_outputs(tmp_path / "leaves", tmp_path / "plain_njit")


@pytest.mark.boundscheck
def test_the_boundscheck_tier_catches_a_slip_in_a_kernel():
    """In the NUMBA_BOUNDSCHECK=1 tier a kernel handed a column its tables lack raises, where
    the compiled code would read and write past the tables."""
    if not numba.config.BOUNDSCHECK:
        pytest.skip("only in the bounds-checked tier (make test runs it)")
    boards = Boards([ROLE_RR], [np.random.default_rng(0)], SensorSettings())
    request = np.frombuffer(b"RRconnect", dtype=np.uint8)
    assert board_handle(boards.tables, 0, 0.0, request, 9, 0) > 0
    with pytest.raises(IndexError):
        board_handle(boards.tables, 1, 0.0, request, 9, 0)  # board 1 of a table of one
