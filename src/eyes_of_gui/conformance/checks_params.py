"""The device's parameters: finding them (``discover``) and checking P-1 .. P-4.

``discover`` reads the device's own list (GET_PARAM_INFO, 1.1) or, without it, GET_PARAM of
every id in the spec's table; the runner saves what it finds and sets it back at the end. The
list is walked to its count (a u16: no cap of the tester's own). P-3 also holds each entry's
range to what SET_PARAM does: its min and max accepted, min - 1 and max + 1 refused. P-4 sends
PARAM_STORAGE LOAD and DEFAULTS only, never STORE: LOAD answering STORAGE_ERROR (a blank flash)
passes when it changed nothing, every parameter is put off its default before DEFAULTS, and a
second LOAD after DEFAULTS shows that DEFAULTS left the flash as it was.
"""

from __future__ import annotations

from eyes_of_gui.conformance.session import Cases, ParamSpec, Session, shows
from eyes_of_gui.protocol import messages as m

LIMP = {m.ParamId.MOTOR_PITCH_ON, m.ParamId.MOTOR_ROLL_ON, m.ParamId.MOTOR_YAW_ON}
"""Parameters never changed by P-3 and P-4: 0 switches a motor off (the gimbal goes limp)."""


def discover(session: Session) -> dict[int, int]:
    """The parameters the device has, into ``session.device``; their values now, by id."""
    device = session.device
    values: dict[int, int] = {}
    if session.has(m.Capability.PARAM_INFO):
        first = session.exchange(m.GetParamInfo(0)).reply
        count = first.count if isinstance(first, m.ParamInfo) else 0
        for index in range(count):
            info = first if index == 0 else session.exchange(m.GetParamInfo(index)).reply
            if not isinstance(info, m.ParamInfo):
                continue
            device.param_info[info.param_id] = info
            device.params[info.param_id] = ParamSpec(info.param_id, info.name, info.minimum,
                                                     info.maximum, info.default)
            values[info.param_id] = info.value
    elif session.has(m.Capability.PARAMS):
        for param in m.PARAMS.values():
            value = session.get_param(param.param_id)
            if value is not None:
                device.params[param.param_id] = ParamSpec(param.param_id, param.name,
                                                          param.minimum, param.maximum,
                                                          param.default)
                values[param.param_id] = value
    return values


def read_all(session: Session) -> dict[int, int | None]:
    return {param_id: session.get_param(param_id) for param_id in session.device.params}


def check_unknown_param(session: Session) -> None:
    """P-1: GET_PARAM and SET_PARAM of an id the device does not have."""
    if not session.has(m.Capability.PARAMS):
        session.skip("P-1", "no PARAMS capability")
        return
    unknown = session.unknown_param_id()
    cases = Cases()
    cases.expect(session.exchange(m.GetParam(unknown)), "NAK UNKNOWN_PARAM", note=f"id {unknown}")
    cases.expect(session.exchange(m.SetParam(unknown, 0)), "NAK UNKNOWN_PARAM",
                 note=f"id {unknown}")
    cases.record(session, "P-1", f"GET_PARAM and SET_PARAM of id {unknown} NAKed UNKNOWN_PARAM")


def check_set_get(session: Session) -> None:
    """P-2: SET_PARAM answers the value, GET_PARAM returns it, also a command later."""
    probe = session.probe_param()
    if probe is None:
        session.skip("P-2", "no PARAMS capability")
        return
    param_id, _now, a, b = probe
    cases = Cases()
    for value in (a, b):
        put = session.exchange(m.SetParam(param_id, value))
        reply = put.reply
        cases.add(put.ack and isinstance(reply, m.ParamValue) and reply.param_id == param_id
                  and reply.value == value,
                  f"SET_PARAM({param_id}, {value}): {put.outcome}, PARAM_VALUE "
                  f"{getattr(reply, 'value', None)}", shows(put))
        session.exchange(m.Ping())
        got = session.get_param(param_id)
        cases.add(got == value, f"GET_PARAM({param_id}) after: {got}, set {value}", [])
    cases.record(session, "P-2", f"parameter {param_id} set to {a} and {b}, read back each time")


def check_param_list(session: Session) -> None:
    """P-3: the PARAM_INFO list against itself, GET_PARAM and the spec's ids."""
    if session.before_1_1("P-3"):
        return
    if not session.has(m.Capability.PARAM_INFO):
        session.skip("P-3", "no PARAM_INFO capability")
        return
    cases = Cases()
    first = session.exchange(m.GetParamInfo(0))
    if not isinstance(first.reply, m.ParamInfo):
        cases.add(False, f"GET_PARAM_INFO(0): {first.outcome}, no PARAM_INFO", shows(first))
        cases.record(session, "P-3", "")
        return
    count = first.reply.count
    seen: set[int] = set()
    for index in range(count):
        exchange = first if index == 0 else session.exchange(m.GetParamInfo(index))
        info = exchange.reply
        if not isinstance(info, m.ParamInfo):
            cases.add(False, f"GET_PARAM_INFO({index}): {exchange.outcome}", shows(exchange))
            continue
        problems = _entry_problems(info, index, count, exchange.seq, seen)
        seen.add(info.param_id)
        value = session.get_param(info.param_id)
        if value != info.value:
            problems.append(f"GET_PARAM says {value}, PARAM_INFO {info.value}")
        elif info.param_id not in LIMP:
            problems += _range_problems(session, info)
        cases.add(not problems, f"entry {index} ({info.name}, id {info.param_id}): "
                  + "; ".join(problems), shows(exchange))
    cases.expect(session.exchange(m.GetParamInfo(count)), "NAK OUT_OF_RANGE",
                 note=f"index {count} = count")
    cases.record(session, "P-3", f"{count} entries, distinct ids, ranges hold, GET_PARAM agrees, "
                 "index count NAKed OUT_OF_RANGE")


def _range_problems(session: Session, info: m.ParamInfo) -> list[str]:
    """SET_PARAM against the entry's range: min and max accepted and in force, min - 1 and
    max + 1 NAKed OUT_OF_RANGE; the value set back after."""
    problems = []
    for value in (info.minimum, info.maximum):
        put = session.exchange(m.SetParam(info.param_id, value))
        reply = put.reply
        if not put.ack or not isinstance(reply, m.ParamValue) or reply.value != value:
            problems.append(f"SET_PARAM {value} (in its range): {put.outcome}, in force "
                            f"{getattr(reply, 'value', None)}")
    for value in (info.minimum - 1, info.maximum + 1):
        if -(2 ** 31) <= value < 2 ** 31:
            put = session.exchange(m.SetParam(info.param_id, value))
            if put.nak_code != m.NakCode.OUT_OF_RANGE:
                problems.append(f"SET_PARAM {value} (out of its range): {put.outcome}")
    session.exchange(m.SetParam(info.param_id, info.value))
    return problems


def _entry_problems(info: m.ParamInfo, index: int, count: int, seq: int, seen: set[int]
                    ) -> list[str]:
    problems = []
    if info.index != index:
        problems.append(f"index {info.index}")
    if info.count != count:
        problems.append(f"count {info.count}, entry 0 said {count}")
    if info.command_seq != seq:
        problems.append(f"command_seq {info.command_seq}, expected {seq}")
    if info.param_id in seen:
        problems.append("id listed twice")
    if not info.minimum <= info.default <= info.maximum:
        problems.append(f"default {info.default} outside {info.minimum}..{info.maximum}")
    if not info.minimum <= info.value <= info.maximum:
        problems.append(f"value {info.value} outside {info.minimum}..{info.maximum}")
    named = m.PARAMS_BY_NAME.get(info.name)
    if named is not None and named.param_id != info.param_id:
        problems.append(f"the spec's id for {info.name} is {named.param_id}")
    return problems


def check_storage(session: Session) -> None:
    """P-4: LOAD (or STORAGE_ERROR changing nothing), DEFAULTS, LOAD again; never STORE."""
    if session.before_1_1("P-4"):
        return
    if not session.has(m.Capability.PARAM_STORAGE):
        session.skip("P-4", "no PARAM_STORAGE capability")
        return
    cases = Cases()
    probe = session.probe_param()
    if probe is not None:
        param_id, _now, a, b = probe
        default = session.device.params[param_id].default
        session.exchange(m.SetParam(param_id, a if a != default else b))
    before, pids = read_all(session), _pids(session)
    load = session.exchange(m.ParamStorage(m.StorageAction.LOAD))
    blank = load.nak_code == m.NakCode.STORAGE_ERROR
    cases.add(load.ack or blank, f"LOAD: {load.outcome}", shows(load))
    stored = read_all(session)
    if blank:
        cases.add(stored == before and _pids(session) == pids,
                  "LOAD of a blank flash " + ("changed nothing" if stored == before else
                                              "changed parameters"), shows(load))
    moved = _off_defaults(session, stored)
    reset = session.exchange(m.ParamStorage(m.StorageAction.DEFAULTS))
    cases.expect(reset, "ACK", note="DEFAULTS")
    now = read_all(session)
    wrong = {pid: v for pid, v in now.items() if v != session.device.params[pid].default}
    cases.add(not wrong, "after DEFAULTS " + (
        ", ".join(f"{session.device.params[p].name}={v} (default "
                  f"{session.device.params[p].default})" for p, v in list(wrong.items())[:3])
        if wrong else "every parameter at its default"), shows(reset))
    again = session.exchange(m.ParamStorage(m.StorageAction.LOAD))
    if blank:
        cases.add(again.nak_code == m.NakCode.STORAGE_ERROR,
                  f"LOAD after DEFAULTS: {again.outcome}, expected STORAGE_ERROR (DEFAULTS must "
                  "not write the flash)", shows(again))
    else:
        reloaded = read_all(session)
        cases.add(again.ack and reloaded == stored, f"LOAD after DEFAULTS: {again.outcome}, "
                  + ("the stored values back" if reloaded == stored else "other values than "
                     "the first LOAD gave (DEFAULTS touched the flash?)"), shows(again))
    cases.record(session, "P-4", ("blank flash: LOAD NAKed STORAGE_ERROR changing nothing; "
                                  if blank else "LOAD put the stored values in force; ")
                 + f"DEFAULTS gave {len(now)} defaults ({moved} put off theirs first); LOAD "
                 "again as before")


def _off_defaults(session: Session, values: dict[int, int | None]) -> int:
    """Put every parameter but the motors' at a value other than its default (and other than
    ``values``' where it can), so DEFAULTS must reset each; how many were moved."""
    moved = 0
    for param_id, spec in session.device.params.items():
        if param_id in LIMP:
            continue
        choices = [v for v in (spec.default + 1, spec.default - 1)
                   if spec.minimum <= v <= spec.maximum]
        choice = next((v for v in choices if v != values.get(param_id)), None)
        choice = choices[0] if choice is None and choices else choice
        if choice is not None and session.exchange(m.SetParam(param_id, choice)).ack:
            moved += 1
    return moved


def _pids(session: Session) -> list[tuple[int, int, int] | None]:
    if not session.has(m.Capability.PID):
        return []
    return [session.get_pid(axis) for axis in range(3)]
