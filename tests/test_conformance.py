"""``eyes-of-conformance``: the emulator keeps the spec's rules; a mutation table of injected
violations (each a ``conformance_doubles`` tap between the tester and the emulator) against the
rules that must flag them; correct devices that must pass; hostile devices; Ctrl-C; the device
left as found; the command line.

The runs use ``emulator://?seed=1&speed=max``: the tester judges device time, so a run takes a
fraction of a second and is the same every time.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conformance_doubles import (
    CORRECT,
    ESCAPED_NAME,
    MUTATIONS,
    AnswersOnlyHello,
    Double,
    FloodingPort,
    MajorTwo,
    MoveInTracking,
    RefusesEverySetParam,
    SilentPort,
    Tap,
)
from eyes_of_gui.conformance import frames
from eyes_of_gui.conformance.__main__ import _print, line_baud, main
from eyes_of_gui.conformance.checks_passive import attitude_problem, euler_quaternion
from eyes_of_gui.conformance.checks_streams import flow_problems
from eyes_of_gui.conformance.host import Host, Outgoing
from eyes_of_gui.conformance.report import FAIL, PASS, SKIP, Report
from eyes_of_gui.conformance.rules import HOST_ONLY, MUST, NEW_IN_1_1, RULE_IDS
from eyes_of_gui.conformance.runner import run
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.transports import open_transport

EMULATOR = "emulator://?seed=1&speed=max"
SPEC = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def _run(url: str = EMULATOR, double: type[Double] | None = None, **options: object) -> Report:
    port = open_transport(url)
    wrapped = Tap(port, double()) if double is not None else port
    try:
        return run(wrapped, name=url, **options)  # type: ignore[arg-type]
    finally:
        port.close()


def _ids(report: Report, outcome: str) -> set[str]:
    return {r.rule_id for r in report.results if r.outcome == outcome}


@pytest.fixture(scope="module")
def emulator_report() -> Report:
    return _run()


def test_every_rule_id_of_the_spec_has_a_check():
    in_spec = set(re.findall(r"\*\*\[([A-Z]-\d+)\]\*\*", SPEC.read_text(encoding="utf-8")))
    assert in_spec == set(RULE_IDS)


def test_the_emulator_keeps_every_rule(emulator_report):
    assert _ids(emulator_report, FAIL) == set()
    assert _ids(emulator_report, SKIP) == set(HOST_ONLY)
    assert {r.rule_id for r in emulator_report.results} == set(RULE_IDS)
    assert emulator_report.device["protocol"] == "1.1"
    assert emulator_report.exit_status() == 0


def test_a_1_0_device_is_not_held_to_what_1_1_added():
    report = _run(EMULATOR + "&protocol=1.0")
    assert _ids(report, SKIP) == set(HOST_ONLY) | set(NEW_IN_1_1)
    assert _ids(report, FAIL) == set()
    assert report.device["protocol"] == "1.0"


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_each_injected_violation_is_flagged_by_its_rule(name):
    double, rule_ids = MUTATIONS[name]
    report = _run(double=double)
    failed = {r.rule_id for r in report.results if r.outcome == FAIL and r.level == MUST}
    assert failed == rule_ids
    assert report.exit_status() == 1
    for row in report.results:
        if row.rule_id in rule_ids and row.outcome == FAIL:
            assert row.evidence and row.explanation


@pytest.mark.parametrize("name", sorted(CORRECT))
def test_a_correct_device_passes(name):
    report = _run(double=CORRECT[name])
    assert _ids(report, FAIL) == set()
    assert _ids(report, SKIP) == set(HOST_ONLY)
    assert report.exit_status() == 0


def test_a_device_with_257_parameters_is_walked_to_the_end():
    report = _run(double=CORRECT["257 parameters"], only=["P-3"])
    row = next(r for r in report.results if r.rule_id == "P-3")
    assert row.outcome == PASS and row.explanation.startswith("257 entries")


@pytest.mark.parametrize("query", ["&mode=tracking", "&mode=idle"])
def test_a_device_booted_elsewhere_is_left_as_it_booted(query):
    port = open_transport(EMULATOR + query)
    try:
        before = port.emulator.mode
        report = run(port)
        assert _ids(report, FAIL) == set()
        assert port.emulator.mode == before
    finally:
        port.close()


@pytest.mark.parametrize("param_id", [m.ParamId.STATUS_PERIOD_MS, m.ParamId.ATTITUDE_PERIOD_MS,
                                      m.ParamId.FRAME_STREAM_DIVIDER])
def test_a_device_with_a_stream_off_passes_and_keeps_it(param_id):
    """A stream off (STATUS_PERIOD_MS, ATTITUDE_PERIOD_MS or FRAME_STREAM_DIVIDER 0: legal
    settings) fails and skips nothing: the run turns it on, then the device gets its 0 back."""
    port = open_transport(EMULATOR)
    try:
        host = Host(port)
        assert host.exchange(m.SetParam(param_id, 0)).ack
        report = run(port)
        assert _ids(report, FAIL) == set() and report.exit_status() == 0
        assert _ids(report, SKIP) == set(HOST_ONLY)
        stereo = next(r for r in report.results if r.rule_id == "S-5").explanation
        assert int(stereo.split()[0]) >= 10, stereo  # S-5, T-2 and H-4 saw the frame stream
        assert port.emulator.firmware.params[param_id] == 0
        assert port.emulator.mode == m.DeviceMode.STREAMING
    finally:
        port.close()


@pytest.mark.parametrize("double", [AnswersOnlyHello, SilentPort, FloodingPort])
def test_a_device_that_shows_little_never_passes(double):
    report = _run(double=double)
    assert report.exit_status() == 1
    assert report.unchecked() is not None and "MUST rules skipped" in report.summary()
    passed = {r.rule_id for r in report.results if r.outcome == PASS and r.level == MUST}
    if double is not AnswersOnlyHello:
        assert not passed & {"F-1", "F-2", "F-3", "Q-1", "Q-3"}


def test_a_device_of_another_major_version_gets_one_line(capsys):
    report = _run(double=MajorTwo)
    assert _ids(report, FAIL) == {"H-2"} and report.exit_status() == 1
    _print(report, "emulator://", 921600)
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "protocol 2.0, another major version" in out


def test_device_texts_cannot_drive_the_terminal(capsys):
    report = _run(double=CORRECT["ANSI escapes in its name"])
    assert report.device["device_name"] == ESCAPED_NAME
    _print(report, "emulator://", 921600)
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\\x1b[2J" in out


def test_the_restore_line_says_what_was_refused():
    report = _run(double=RefusesEverySetParam)
    note = report.notes[-1]
    assert note.startswith(f"restored: 0 of {len(m.PARAMS)} parameters")
    assert "refused: parameters [" in note


_INTERRUPTED_RUN = """
import json, sys
from eyes_of_gui.conformance import runner
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.transports import open_transport
port = open_transport("emulator://?seed=1")
port.emulator.firmware.set_param(m.ParamId.SPEED_LIMIT_DPS, 77)
attempt = runner._attempt
def announce(session, check):
    if check.ids[0] == "M-1":
        print("checking", flush=True)
    return attempt(session, check)
runner._attempt = announce
try:
    runner.run(port, say=lambda line: print(line, file=sys.stderr, flush=True))
except runner.InterruptedRunError as exc:
    speed = port.emulator.firmware.params[m.ParamId.SPEED_LIMIT_DPS]
    print(json.dumps({"note": exc.note, "mode": int(port.emulator.mode), "speed": speed}))
"""


def _interrupted(times: int) -> dict:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    child = subprocess.Popen([sys.executable, "-c", _INTERRUPTED_RUN], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert child.stdout.readline().strip() == "checking"
        child.send_signal(signal.SIGINT)
        if times == 2:
            assert child.stderr.readline().startswith("interrupted: restoring")
            child.send_signal(signal.SIGINT)
        out, _err = child.communicate(timeout=60)
    finally:
        child.kill()
    return json.loads(out.strip().splitlines()[-1])


def test_ctrl_c_restores_the_device():
    state = _interrupted(1)
    assert state["note"].startswith("restored: ")
    assert state["mode"] == m.DeviceMode.STREAMING and state["speed"] == 77


def test_a_second_ctrl_c_skips_the_restore_saying_so():
    state = _interrupted(2)
    assert state["note"].startswith("interrupted again: settings not restored")


@pytest.mark.parametrize("keep_settings", [False, True])
def test_the_device_is_left_as_found(keep_settings):
    port = open_transport(EMULATOR)
    try:
        emulator = port.emulator
        emulator.firmware.set_param(m.ParamId.SPEED_LIMIT_DPS, 77)
        params, pids = dict(emulator.firmware.params), [emulator.pid(a) for a in range(3)]
        run(port, keep_settings=keep_settings)
        assert emulator.mode == m.DeviceMode.STREAMING
        assert emulator.firmware.flash.stored is None
        after = dict(emulator.firmware.params)
        if keep_settings:
            assert after[m.ParamId.SPEED_LIMIT_DPS] == 40  # PARAM_STORAGE DEFAULTS, not undone
        else:
            assert after == params
            assert [emulator.pid(a) for a in range(3)] == pids
    finally:
        port.close()


def test_only_load_and_defaults_leave_the_host():
    port = open_transport(EMULATOR)
    try:
        host = Host(port)
        for payload in (b"\x00", b"", b"\x03", b"\xff", b"\x01\x00"):
            with pytest.raises(ValueError, match="STORE"):
                host.send(Outgoing(m.MessageType.PARAM_STORAGE, payload, "PARAM_STORAGE"))
        assert not host.sent
    finally:
        port.close()


def test_broken_frames_are_broken_as_named():
    payload = m.SetParam(3, 50).encode_payload()
    assert frames.decode_body(frames.bad_cobs(0x0C, payload, 9)[1:-1]) is None
    body = frames.decode_body(frames.other_version(0x0C, payload, 9)[1:-1])
    assert body is not None and body[0] >> 4 == 2
    good = frames.decode_body(frames.raw_frame(0x0C, payload, 9)[1:-1])
    bad = frames.decode_body(frames.bad_crc(0x0C, payload, 9)[1:-1])
    assert good is not None and bad is not None and good[:-4] == bad[:-4] and good != bad


def _flow(**fields: int) -> m.FlowReport:
    values = dict.fromkeys(("frame_id", "t_us", "left_dx_q", "left_dy_q", "right_dx_q",
                            "right_dy_q", "fused_dx_q", "fused_dy_q", "rotation_q",
                            "valid_flags", "correction_dx_q", "correction_dy_q",
                            "correction_pitch_cdeg", "correction_yaw_cdeg"), 0)
    return m.FlowReport(**{**values, **fields})


def test_flow_field_rules():
    both = int(m.FlowValid.LEFT_VALID | m.FlowValid.RIGHT_VALID | m.FlowValid.FUSED_VALID)
    good = _flow(valid_flags=both, left_dx_q=3, right_dx_q=0, fused_dx_q=2, left_dy_q=-3,
                 right_dy_q=0, fused_dy_q=-2, rotation_q=-3)
    assert flow_problems(good, tracking=False) == []
    assert flow_problems(_flow(valid_flags=both, left_dx_q=3, fused_dx_q=1), tracking=False)
    assert flow_problems(_flow(left_dx_q=5), tracking=False)
    assert flow_problems(_flow(correction_yaw_cdeg=3), tracking=False)
    assert not flow_problems(_flow(correction_yaw_cdeg=3), tracking=True)
    one = _flow(valid_flags=int(m.FlowValid.RIGHT_VALID), right_dx_q=7, fused_dx_q=7)
    assert flow_problems(one, tracking=False) == []


def test_attitude_rules():
    w, x, y, z = euler_quaternion(30.0, 10.0, -5.0)
    good = m.Attitude(0, w, x, y, z, 1000, -500, 3000, (0, 0, 0), (0, 0, 16384))
    assert attitude_problem(good) is None
    assert "deg" in attitude_problem(m.Attitude(0, w, x, y, z, 1000, -500, 3100, (0, 0, 0),
                                                (0, 0, 0)))
    assert "|q|" in attitude_problem(m.Attitude(0, 2 * w, x, y, z, 1000, -500, 3000, (0, 0, 0),
                                                (0, 0, 0)))


def test_usage_errors_exit_2(capsys):
    for argv in (["--only", "Z-9", EMULATOR], ["--baud", "0", EMULATOR], []):
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("usage: eyes-of-conformance")


def test_a_port_that_cannot_be_opened_is_one_line(capsys, tmp_path):
    missing = str(tmp_path / "ttyNOPE")
    assert main([missing]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"eyes-of-conformance: cannot open {missing}")
    assert main(["emulator://?timing=warp"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_json_report(tmp_path, capsys):
    path = tmp_path / "report.json"
    assert main([EMULATOR, "--only", "H-1,a-5", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "H-1   MUST   pass    HELLO is answered" in out and "2 checks: 2 pass, 0 fail" in out
    report = json.loads(path.read_text(encoding="utf-8"))
    assert [r["rule_id"] for r in report["results"]] == ["H-1", "A-5"]
    assert report["exit_status"] == 0 and report["summary"]["pass"] == 2
    assert all(r["evidence"] for r in report["results"])
    assert main([EMULATOR, "--json", str(tmp_path / "no" / "such.json")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_must_failure_exits_1():
    report = _run(double=MoveInTracking, only=["M-7"])
    assert report.exit_status() == 1 and "failed: M-7" in report.summary()


def test_the_line_rate_of_an_emulator_url():
    assert line_baud("emulator://?baud=115200", None) == 115200
    assert line_baud("emulator://?baud=115200", 230400) == 230400
    assert line_baud("/dev/ttyACM0", None) == 921600


def test_runs_as_a_module():
    result = subprocess.run([sys.executable, "-m", "eyes_of_gui.conformance", EMULATOR,
                             "--only", "M-1"], capture_output=True, text=True, timeout=60,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert "1 checks: 1 pass" in result.stdout
