"""How long the link's reader lets bytes gather after a read (pure timing policy, no I/O)."""

from __future__ import annotations

import pytest

from eyes_of_gui.protocol import gathering
from eyes_of_gui.protocol.gathering import (
    FRAME_LEAD_S,
    GATHER_BELOW_BYTES,
    GATHER_S,
    QUIET_GATHER_S,
    GatherPolicy,
)

ROUTINE = dict(routine_only=True, partial=False, awaiting_answer=False)
PERIOD_S = 0.2113


@pytest.mark.parametrize(
    ("read_bytes", "routine_only", "partial", "awaiting_answer", "expected"),
    [
        (GATHER_BELOW_BYTES, True, False, False, 0.0),
        (60, True, False, False, QUIET_GATHER_S),
        (60, False, False, False, GATHER_S),
        (60, True, True, False, GATHER_S),
        (60, True, False, True, GATHER_S),
    ],
    ids=["fast stream", "telemetry only", "frame or answer", "inside a message", "command out"],
)
def test_what_the_read_brought_sets_the_wait(read_bytes, routine_only, partial,
                                             awaiting_answer, expected):
    assert GatherPolicy().wait_s(0.0, read_bytes, routine_only=routine_only, partial=partial,
                                 awaiting_answer=awaiting_answer) == expected


def _steady(policy: GatherPolicy, frames: int = 6) -> float:
    """Frames every PERIOD_S; returns when the last one arrived."""
    for i in range(frames):
        policy.note_frame(10.0 + i * PERIOD_S)
    return 10.0 + (frames - 1) * PERIOD_S


def test_a_quiet_wait_ends_a_little_before_the_next_frame_is_due():
    policy = GatherPolicy()
    last_s = _steady(policy)
    assert policy.next_frame_s() == pytest.approx(last_s + PERIOD_S)
    assert policy.wait_s(last_s + 0.05, 60, **ROUTINE) == QUIET_GATHER_S
    now_s = last_s + PERIOD_S - FRAME_LEAD_S - 0.015
    assert policy.wait_s(now_s, 60, **ROUTINE) == pytest.approx(0.015)
    # Inside the lead, and while the frame is late: the short wait, until it comes.
    assert policy.wait_s(last_s + PERIOD_S - 0.005, 60, **ROUTINE) == GATHER_S
    assert policy.wait_s(last_s + PERIOD_S + 0.05, 60, **ROUTINE) == GATHER_S


def test_a_frame_a_whole_interval_overdue_is_no_longer_waited_for():
    policy = GatherPolicy()
    last_s = _steady(policy)
    assert policy.wait_s(last_s + 2.01 * PERIOD_S, 60, **ROUTINE) == QUIET_GATHER_S


def test_one_dropped_frame_does_not_move_the_expected_time():
    policy = GatherPolicy()
    last_s = _steady(policy)
    policy.note_frame(last_s + 2 * PERIOD_S)
    assert policy.next_frame_s() == pytest.approx(last_s + 3 * PERIOD_S)


def test_no_steady_stream_no_expectation():
    policy = GatherPolicy()
    assert policy.next_frame_s() is None
    policy.note_frame(1.0)
    assert policy.next_frame_s() is None
    policy.note_frame(1.0 + gathering.MAX_FRAME_INTERVAL_S + 0.5)
    assert policy.next_frame_s() is None
    _steady(policy)
    policy.reset()
    assert policy.next_frame_s() is None
    assert policy.wait_s(100.0, 60, **ROUTINE) == QUIET_GATHER_S


def test_a_policy_may_be_given_its_own_waits():
    policy = GatherPolicy(gather_s=0.002, quiet_gather_s=0.020)
    assert policy.wait_s(0.0, 60, **ROUTINE) == 0.020
    assert policy.wait_s(0.0, 60, routine_only=False, partial=False,
                         awaiting_answer=False) == 0.002
    assert GatherPolicy(gather_s=0.0, quiet_gather_s=0.0).wait_s(0.0, 60, **ROUTINE) == 0.0


def test_a_policy_that_does_not_foresee_frames_waits_the_whole_quiet_wait_before_one():
    policy = GatherPolicy(foresee_frames=False)
    last_s = _steady(policy)
    assert policy.wait_s(last_s + PERIOD_S - FRAME_LEAD_S - 0.015, 60, **ROUTINE) \
        == QUIET_GATHER_S
    assert policy.wait_s(last_s + PERIOD_S - 0.005, 60, **ROUTINE) == QUIET_GATHER_S
