"""The rules of ``docs/protocol.md`` that the tester checks: id, level and one line each.

Every id in bold brackets in the spec (``**[A-1]**``) has an entry here, grouped by letter in
the order of the spec's sections (text, frames, sizes, sequence numbers, handshake, answers,
duplicates, modes, timing, values, parameters); S-1 has two, one for its MUST and one for its
SHOULD. ``NEW_IN_1_1`` names the rules a 1.0 device is not held to (the spec's section 14 lists
what 1.1 added), ``HOST_ONLY`` the one a device can't be tested on. Pure values.
"""

from __future__ import annotations

from typing import NamedTuple

MUST = "MUST"
SHOULD = "SHOULD"


class Rule(NamedTuple):
    """One testable sentence of the spec."""

    rule_id: str
    level: str
    text: str


RULES: tuple[Rule, ...] = (
    Rule("C-1", MUST, "a sender sends no text longer than 64 bytes (a host rule)"),
    Rule("C-2", MUST, "a text count over 64 is NAKed BAD_PAYLOAD"),
    Rule("C-3", MUST, "text that is not valid UTF-8 is accepted"),
    Rule("F-1", MUST, "a 0x00 before and after every frame"),
    Rule("F-2", MUST, "every frame the device sends has the right CRC-32"),
    Rule("F-3", MUST, "reserved ver_flags bits 1..3 are sent as 0"),
    Rule("F-4", MUST, "a frame of another version is dropped, never answered"),
    Rule("F-5", MUST, "a frame with a bad CRC or invalid COBS is not answered or carried out"),
    Rule("F-6", MUST, "after garbage, overlong runs, bad COBS or CRC the next frame is answered"),
    Rule("S-1", MUST, "max_payload holds the largest payload the device sends"),
    Rule("S-1", SHOULD, "max_payload is at least 1024"),
    Rule("S-2", MUST, "a HELLO with a 64-byte host name is accepted"),
    Rule("S-5", MUST, "STEREO_FRAME is HELLO_REPLY's size, 22 + 2(4 + HW) bytes, pixels in bits"),
    Rule("Q-1", MUST, "device seq goes up by 1 (mod 65536) for every frame sent"),
    Rule("Q-3", MUST, "the device sends no type id below 0x80"),
    Rule("H-1", MUST, "HELLO is answered HELLO_REPLY, then ACK (1.1: naming the HELLO's seq)"),
    Rule("H-2", MUST, "HELLO_REPLY.protocol_major is 1"),
    Rule("H-3", MUST, "another major gets NAK VERSION_MISMATCH, every command too, until a match"),
    Rule("H-4", MUST, "HELLO changes no mode, parameter or stream"),
    Rule("H-5", MUST, "HELLO empties the duplicate memory"),
    Rule("A-1", MUST, "every intact command frame gets exactly one ACK/NAK with its seq and type"),
    Rule("A-2", MUST, "a reply comes before its ACK; a NAK never follows a reply"),
    Rule("A-3", MUST, "every reply carries its command's seq (1.1)"),
    Rule("A-4", SHOULD, "an answer starts within 20 ms plus the frame on the wire"),
    Rule("A-5", MUST, "unknown and device -> host type ids are NAKed UNKNOWN_COMMAND"),
    Rule("A-6", MUST, "a payload shorter than the layout is NAKed BAD_PAYLOAD"),
    Rule("A-7", MUST, "values out of range are NAKed OUT_OF_RANGE, changing nothing"),
    Rule("A-8", MUST, "bytes after a command's layout are ignored"),
    Rule("A-9", MUST, "STATUS.commands_received counts every answered frame, duplicates too"),
    Rule("A-10", MUST, "several faults: the fields' NAK (payload, range) before the mode's"),
    Rule("D-1", MUST, "a retransmission is answered again, the same, and not carried out again"),
    Rule("D-2", MUST, "that holds for any of the last 8 commands answered"),
    Rule("D-3", MUST, "a frame without RETRANSMIT is a new command, even if its seq repeats"),
    Rule("M-1", MUST, "START in IDLE gives STREAMING"),
    Rule("M-2", MUST, "START in any other mode is ACKed and changes nothing"),
    Rule("M-3", MUST, "STOP gives IDLE from any mode and clears REFERENCE_SET"),
    Rule("M-4", MUST, "SET_REFERENCE: IDLE BAD_STATE, STREAMING/FLOW -> FLOW, TRACKING stays"),
    Rule("M-5", MUST, "SET_TRACKING(0 or 1) in IDLE or STREAMING is NAKed BAD_STATE"),
    Rule("M-6", MUST, "SET_TRACKING(1) in FLOW gives TRACKING, (0) in TRACKING gives FLOW"),
    Rule("M-7", MUST, "MOVE in TRACKING is NAKed BAD_STATE"),
    Rule("M-8", MUST, "CALIBRATE: IDLE BAD_STATE; elsewhere CALIBRATED + a reference, same mode"),
    Rule("T-1", MUST, "STATUS and ATTITUDE keep their periods (10 %), STATUS 50 ms after a change"),
    Rule("T-2", MUST, "after STOP's ACK no frame read after the STOP, no FLOW, follows"),
    Rule("T-3", MUST, "a new period at once, missed periods not made up, no time going back"),
    Rule("T-4", MUST, "STATUS within 50 ms of an error bit's change, also at STATUS_PERIOD_MS 0"),
    Rule("T-5", MUST, "streams the line can't carry are thinned: answers never wait behind them"),
    Rule("V-1", MUST, "FLOW: invalid values 0, fused mean / single, rotation, no correction"),
    Rule("V-4", MUST, "ATTITUDE Euler angles match the quaternion (0.5 deg), |q| = 1 (1e-3)"),
    Rule("P-1", MUST, "GET_PARAM / SET_PARAM of an unknown id is NAKed UNKNOWN_PARAM"),
    Rule("P-2", MUST, "SET_PARAM answers the value in force; GET_PARAM returns it after"),
    Rule("P-3", MUST, "PARAM_INFO lists count distinct ids that GET_PARAM agrees with (1.1)"),
    Rule("P-4", MUST, "PARAM_STORAGE DEFAULTS and LOAD do as section 12 says (1.1)"),
)

RULE_IDS: tuple[str, ...] = tuple(dict.fromkeys(rule.rule_id for rule in RULES))
"""Every id once, in the spec's order."""

NEW_IN_1_1: dict[str, str] = {
    "A-3": "replies carry no command_seq before protocol 1.1",
    "D-2": "a 1.0 device was only held to remember its last command",
    "P-3": "GET_PARAM_INFO / PARAM_INFO came with protocol 1.1",
    "P-4": "PARAM_STORAGE came with protocol 1.1",
}
"""Rules skipped on a device that answers HELLO as protocol 1.0, and why."""

HOST_ONLY: dict[str, str] = {
    "C-1": "a rule for the sender of text, i.e. the host: nothing a device can be tested on",
}


def rule(rule_id: str, level: str | None = None) -> Rule:
    """The entry for ``rule_id`` (its MUST when it has two levels, unless ``level`` says)."""
    for entry in RULES:
        if entry.rule_id == rule_id and (level is None or entry.level == level):
            return entry
    raise KeyError(f"no rule {rule_id} {level or ''}".strip())
