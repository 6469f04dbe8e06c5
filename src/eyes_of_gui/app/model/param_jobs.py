"""What the parameter panel asks the device, job by job, and what it makes of the answers
(no Qt; GUI thread).

A job is a read (GET_PARAM_INFO 0..count-1, or GET_PARAM over the documented ``PARAMS`` for a
device that can't list its parameters, dropping the ids it answers UNKNOWN_PARAM; GET_PID of
the three axes), a write (SET_PARAM of each changed value, SET_PID of each changed axis; the
value in force read back when the answer did not carry it) or a storage action (PARAM_STORAGE
STORE; DEFAULTS and LOAD followed by a read). Its commands go out through a ``CommandBatch``;
each result fed to ``show_result`` updates ``params`` and tells the ``ParamView`` what to show;
at the end ``finished`` gets one summary line. PID_VALUES answers are noted whoever asked.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from eyes_of_gui.app.model.command_batch import CommandBatch
from eyes_of_gui.app.model.command_status import describe_result
from eyes_of_gui.app.model.param_table import DeviceParams, ParamEntry
from eyes_of_gui.app.model.words import counted
from eyes_of_gui.protocol.messages import (
    PARAMS,
    Axis,
    Capability,
    Command,
    GetParam,
    GetParamInfo,
    GetPid,
    NakCode,
    ParamInfo,
    ParamStorage,
    ParamValue,
    PidValues,
    SetParam,
    StorageAction,
)

MAX_PARAMS = 1000
"""Most list entries read (a device's count is a u16; a sane one has a few dozen)."""
_AFTER_STORAGE = {StorageAction.DEFAULTS: "Restored the defaults",
                  StorageAction.LOAD: "Loaded the values stored in the flash"}
_STORED = "Stored the parameters and PID gains in force in the device's flash"
_JOBS = {StorageAction.STORE: "store", StorageAction.LOAD: "load",
         StorageAction.DEFAULTS: "defaults"}


class ParamView(Protocol):
    """What a job tells the panel."""

    def show_device_value(self, param_id: int, value: int) -> None:
        """``value`` is in force on the device."""

    def mark(self, param_id: int, outcome: str, text: str, tooltip: str) -> None:
        """What became of writing ``param_id``."""

    def show_list(self, entries: list[ParamEntry], values: dict[int, int]) -> None:
        """A read brought this list (``params.documented`` says whose) and these values."""

    def show_pids(self) -> None:
        """``params.pids`` changed."""

    def finished(self, summary: str, ok: bool, announce: bool) -> None:
        """The job ended: one line, whether all went well, whether it is for the status bar."""


@dataclass
class _Job:
    name: str
    announce: bool
    notes: list[str]
    written: int = 0
    prefix: str = ""
    reading: bool = False


class ParamJobs:
    """Runs one job at a time for a ``ParamView``; ``params`` is what was learnt."""

    def __init__(self, send: Callable[[Command], None], view: ParamView) -> None:
        self._batch = CommandBatch(send)
        self._view = view
        self.params = DeviceParams()
        self.capabilities = 0
        self._job: _Job | None = None
        self._infos: dict[int, ParamInfo] = {}
        self._answered: dict[int, int] = {}
        self._fallback = False

    @property
    def busy(self) -> bool:
        return self._job is not None

    def can(self, capability: Capability) -> bool:
        return bool(self.capabilities & capability)

    def new_device(self, capabilities: int) -> None:
        """Forget everything: another device (or the same one anew) is connected."""
        self.cancel()
        self.capabilities = capabilities
        self.params = DeviceParams()

    def cancel(self) -> None:
        """Drop the job (the link closed); answers still to come are ignored."""
        self._batch.cancel()
        self._job = None

    def owns(self, command: Any) -> bool:
        return self._batch.owns(command)

    # ------------------------------------------------------------------ starting

    def _start(self, name: str, announce: bool = True) -> bool:
        if self._job is not None:
            return False
        self._job = _Job(name, announce, [])
        return True

    def read(self, *, announce: bool = True) -> bool:
        """Read the list and values back, and the PID gains."""
        if not self._start("read", announce):
            return False
        self._queue_read()
        return True

    def _queue_read(self) -> None:
        assert self._job is not None
        self._job.reading = True
        self._infos, self._answered = {}, {}
        self._fallback = not self.can(Capability.PARAM_INFO)
        commands: list[Command] = []
        if self.can(Capability.PARAM_INFO):
            commands.append(GetParamInfo(0))
        elif self.can(Capability.PARAMS):
            commands += [GetParam(param_id) for param_id in PARAMS]
        if self.can(Capability.PID):
            commands += [GetPid(int(axis)) for axis in Axis]
        if not commands:
            self._job.notes.append("this device takes neither parameters nor PID gains")
        self._batch.add(commands)
        self._end_if_done()

    def write(self, values: dict[int, int], pids: list[Command]) -> bool:
        """SET_PARAM each of ``values`` (by id), then the SET_PIDs given."""
        if not self._start("write"):
            return False
        self._batch.add([SetParam(param_id, value) for param_id, value in values.items()]
                        + pids)
        self._end_if_done()
        return True

    def storage(self, action: StorageAction, unwritten: int = 0) -> bool:
        """PARAM_STORAGE ``action`` (``unwritten``: edited values STORE leaves out)."""
        if not self._start(_JOBS[action]):
            return False
        assert self._job is not None
        if action is StorageAction.STORE and unwritten:
            verb = "was" if unwritten == 1 else "were"
            self._job.notes.append(f"{counted(unwritten, 'edited value')} not written yet "
                                   f"{verb} not stored - Write, then Store")
        self._batch.add([ParamStorage(int(action))])
        return True

    # ------------------------------------------------------------------ answers

    def show_result(self, result: Any) -> None:
        """Feed every command result."""
        if isinstance(result.reply, PidValues):
            self.params.note_pid(result.reply)
            self._view.show_pids()
        if not self._batch.finished(result) or self._job is None:
            return
        command = result.command
        if isinstance(command, GetParamInfo):
            self._on_info(command, result)
        elif isinstance(command, GetParam):
            self._on_value(result)
        elif isinstance(command, SetParam):
            self._on_written(command, result)
        elif isinstance(command, ParamStorage):
            self._on_storage(command, result)
        elif result.outcome != "ack":  # SET_PID / GET_PID: the PID panel shows them too
            self._job.notes.append(describe_result(result))
        self._end_if_done()

    def _on_info(self, command: GetParamInfo, result: Any) -> None:
        assert self._job is not None
        reply = result.reply
        if result.ok and isinstance(reply, ParamInfo):
            self._infos[reply.index] = reply
            if command.index == 0:
                if reply.count > MAX_PARAMS:
                    self._job.notes.append(f"the device lists {reply.count} parameters; the "
                                           f"first {MAX_PARAMS} are shown")
                self._batch.add(GetParamInfo(i) for i in range(1, min(reply.count, MAX_PARAMS)))
        elif (command.index == 0 and result.outcome == "nak"
              and result.code in (NakCode.UNKNOWN_COMMAND, NakCode.NOT_SUPPORTED)):
            # It says it lists its parameters but doesn't: the documented list it is.
            self._fallback = True
            self._batch.add(GetParam(param_id) for param_id in PARAMS)
        else:
            self._job.notes.append(describe_result(result))

    def _on_value(self, result: Any) -> None:
        assert self._job is not None
        reply = result.reply
        if result.ok and isinstance(reply, ParamValue):
            if self._job.reading:
                self._answered[reply.param_id] = reply.value
            self._note_value(reply.param_id, reply.value)
        elif not (self._fallback and result.code == NakCode.UNKNOWN_PARAM):
            self._job.notes.append(describe_result(result))

    def _on_written(self, command: SetParam, result: Any) -> None:
        assert self._job is not None
        reply, param_id = result.reply, command.param_id
        if result.ok and isinstance(reply, ParamValue):
            self._job.written += 1
            self._note_value(reply.param_id, reply.value)
            entry = self.params.entry(param_id)
            kept = entry.value_text(reply.value) if entry is not None else str(reply.value)
            self._view.mark(param_id, "ack", "written" if reply.value == command.value
                            else f"written; in force: {kept}", "")
            return
        sentence = describe_result(result)
        if result.ok:
            self._job.written += 1
        else:
            self._job.notes.append(sentence)
        self._view.mark(param_id, result.outcome, "written; reading back" if result.ok
                        else _brief(result.outcome, sentence), sentence)
        self._batch.add([GetParam(param_id)])  # what is in force now

    def _on_storage(self, command: ParamStorage, result: Any) -> None:
        assert self._job is not None
        if not result.ok:
            self._job.notes.append(describe_result(result))
            return
        action = StorageAction(command.action)
        if action is StorageAction.STORE:
            self._job.prefix = _STORED
        else:
            self._job.prefix = _AFTER_STORAGE[action]
            self._queue_read()

    def _note_value(self, param_id: int, value: int) -> None:
        self.params.values[param_id] = value
        self._view.show_device_value(param_id, value)

    # ------------------------------------------------------------------ the end

    def _end_if_done(self) -> None:
        job = self._job
        if job is None or not self._batch.idle:
            return
        self._job = None
        if job.reading:
            self._apply_read(job)
        summary = self._summary(job)
        parts = [summary, *job.notes] if summary else list(job.notes)
        self._view.finished(". ".join(parts) + ".", not job.notes,
                            job.announce or bool(job.notes))

    def _summary(self, job: _Job) -> str:
        if job.reading:
            pids = (f" and the PID gains of {len(self.params.pids)} axes"
                    if self.params.pids else "")
            read = f"read {len(self.params.entries)} parameters{pids} back"
            return f"{job.prefix}, {read}" if job.prefix else read[0].upper() + read[1:]
        if job.name == "write":
            return f"Wrote {counted(job.written, 'value')}"
        return job.prefix

    def _apply_read(self, job: _Job) -> None:
        """The list the read brought (or the one known, when it brought none)."""
        if not self._fallback and self._infos:
            infos = [self._infos[i] for i in sorted(self._infos)]
            count = min(infos[0].count, MAX_PARAMS)
            if len(infos) < count:
                job.notes.append(f"{count - len(infos)} of the device's {count} list "
                                 "entries did not come - Read again")
            entries = [ParamEntry.from_info(info) for info in infos]
            values = {info.param_id: info.value for info in infos}
        elif self._fallback and self._answered:
            entries = [ParamEntry.from_documented(p) for param_id, p in PARAMS.items()
                       if param_id in self._answered]
            values = dict(self._answered)
        else:
            entries, values = self.params.entries, {}
        self.params.entries = entries
        self.params.documented = self._fallback and bool(entries)
        self.params.values.update(values)
        self._view.show_list(entries, values)


def _brief(outcome: str, sentence: str) -> str:
    """A row's few words for a write that failed: the sentence's reason, without the command's
    name and the remedy (the row's tooltip has the whole sentence)."""
    reason = sentence.split(": ", 1)[-1].split(" - ", 1)[0]
    return f"refused: {reason}" if outcome == "nak" else reason
