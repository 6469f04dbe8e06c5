"""Export: exact values, commands matched; only an earlier export replaced; full disks harmless."""

from __future__ import annotations

import errno
import json
import math
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from eyes_of_gui.protocol.framing import FLAG_RETRANSMIT, encode
from eyes_of_gui.protocol.messages import (
    Ack,
    Attitude,
    FlowReport,
    Nak,
    NakCode,
    ParamId,
    ParamValue,
    PidValues,
    Ping,
    SetParam,
    SetPid,
    Status,
    StereoFrame,
)
from eyes_of_gui.recording import (
    MessageStream,
    RecordingReader,
    RecordingWriter,
    RecordKind,
    synthetic,
)
from eyes_of_gui.recording import export_npz as export_npz_module
from eyes_of_gui.recording.export_csv import export_csv, read_csv_table
from eyes_of_gui.recording.export_npz import export_npz, load_npz
from eyes_of_gui.recording.exporting import ExportError
from eyes_of_gui.recording.tables import TABLES
from folder_snapshot import snapshot
from small_disk import SmallDisk


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "session.eofrec"
    synthetic.write_session(path, synthetic.session(6.0, seed=2), max_chunk_bytes=500, seed=9)
    return path


@pytest.fixture(scope="module")
def decoded(recording):
    return [m for m in MessageStream(RecordingReader(recording)) if m.from_device]


def _of(decoded, cls):
    return [m for m in decoded if type(m.message) is cls]


def _expected_flow(m):
    f = m.message
    return [m.t_ns / 1e9, m.seq, f.frame_id, f.t_us, f.left_dx, f.left_dy, f.right_dx,
            f.right_dy, f.fused_dx, f.fused_dy, f.rotation, f.valid_flags, f.correction_dx,
            f.correction_dy, f.correction_pitch_deg, f.correction_yaw_deg]


def _expected_attitude(m):
    a = m.message
    return [m.t_ns / 1e9, m.seq, a.t_us, a.quat_w, a.quat_x, a.quat_y, a.quat_z, a.pitch_deg,
            a.roll_deg, a.yaw_deg, *a.gyro_raw, *a.accel_raw]


def _expected_status(m):
    s = m.message
    return [m.t_ns / 1e9, m.seq, s.t_us, s.mode, s.flags, s.error_bits, s.frames_captured,
            s.frames_dropped, s.commands_received, s.frame_period_us]


SCALAR_TABLES = (
    ("flow", FlowReport, _expected_flow),
    ("attitude", Attitude, _expected_attitude),
    ("status", Status, _expected_status),
)


def _parse(value: str):
    try:
        return int(value)
    except ValueError:
        return float(value)


def test_csv_values_equal_the_decoded_messages(tmp_path, recording, decoded):
    out = tmp_path / "csv"
    summary = export_csv(recording, out)
    assert summary.out == out and not summary.truncated
    for name, cls, expected in SCALAR_TABLES:
        header, rows = read_csv_table(out / f"{name}.csv")
        assert header == [c.name for c in TABLES[name].scalar_columns]
        want = [expected(m) for m in _of(decoded, cls)]
        assert [[_parse(v) for v in row] for row in rows] == want, name
        assert summary.rows[name] == len(want)
    header, rows = read_csv_table(out / "frames.csv")
    assert "left" not in header and header[:3] == ["t_rx_s", "seq", "frame_id"]
    frames = _of(decoded, StereoFrame)
    assert [int(r[2]) for r in rows] == [m.message.frame_id for m in frames]
    assert [float(r[0]) for r in rows] == [m.t_ns / 1e9 for m in frames]
    meta = json.loads((out / "recording.json").read_text())
    assert meta["header"]["port"] == "synthetic://" and meta["truncated"] is False
    assert not list(tmp_path.glob("*.partial"))


def test_npz_arrays_equal_the_decoded_messages(tmp_path, recording, decoded, monkeypatch):
    monkeypatch.setattr(export_npz_module, "FLUSH_ROWS", 7)
    out = tmp_path / "run.npz"
    export_npz(recording, out)
    data = load_npz(out)
    frames = _of(decoded, StereoFrame)
    assert data["frames/left"].dtype == np.uint8
    assert data["frames/left"].shape == (len(frames), 18, 18)
    assert np.array_equal(data["frames/left"], np.stack([m.message.left.pixels for m in frames]))
    assert np.array_equal(data["frames/right"], np.stack([m.message.right.pixels for m in frames]))
    assert data["frames/frame_id"].tolist() == [m.message.frame_id for m in frames]
    assert data["frames/t_end_us"].tolist() == [m.message.t_end_us for m in frames]
    assert data["frames/t_rx_s"].tolist() == [m.t_ns / 1e9 for m in frames]
    for name, cls, expected in SCALAR_TABLES:
        columns = TABLES[name].scalar_columns
        got = list(zip(*(data[f"{name}/{c.name}"].tolist() for c in columns), strict=True))
        assert [list(row) for row in got] == [expected(m) for m in _of(decoded, cls)], name
    meta = json.loads(str(data["meta/recording_json"]))
    assert meta["rows"]["frames"] == len(frames)
    assert data["commands/command"].tolist() == ["Hello", "Start", "SetReference"]
    assert data["commands/outcome"].tolist() == ["ack", "ack", "ack"]
    assert not [p for p in tmp_path.iterdir() if p.name != "run.npz"]


def test_compressed_npz_loads_the_same(tmp_path, recording):
    plain = load_npz(export_npz(recording, tmp_path / "a.npz").out)
    packed_summary = export_npz(recording, tmp_path / "b.npz", compress=True)
    packed = load_npz(packed_summary.out)
    assert packed.keys() == plain.keys()
    assert all(np.array_equal(plain[k], packed[k]) for k in plain if k != "meta/recording_json")
    assert packed_summary.out.stat().st_size < (tmp_path / "a.npz").stat().st_size


def _commands_recording(path):
    with RecordingWriter(path) as writer:
        def tx(t, message, seq, flags=0):
            writer.append(RecordKind.TX, encode(message, seq, flags=flags), t)

        def rx(t, message, seq):
            writer.append(RecordKind.RX, encode(message, seq), t)

        tx(1_000, Ping(), 0)
        tx(101_000, Ping(), 0, FLAG_RETRANSMIT)
        rx(102_000, Ack(0, Ping.TYPE_ID), 0)
        tx(200_000, SetParam(ParamId.SPEED_LIMIT_DPS, 500), 1)
        rx(201_000, Nak(1, SetParam.TYPE_ID, NakCode.OUT_OF_RANGE), 1)
        tx(300_000, SetPid(0, 400, 100, 500), 2)
        rx(301_000, PidValues(0, 400, 100, 500), 2)
        rx(301_500, Ack(2, SetPid.TYPE_ID), 3)
        rx(302_000, ParamValue(ParamId.SPEED_LIMIT_DPS, 40), 4)
        tx(400_000, Ping(), 3)
        rx(500_000, Ack(9, Ping.TYPE_ID), 5)
        writer.append_event("lost", t_ns=600_000, reason="unplugged")


def test_commands_are_matched_with_their_answers(tmp_path):
    path = tmp_path / "cmds.eofrec"
    _commands_recording(path)
    summary = export_csv(path, tmp_path / "out")
    header, rows = read_csv_table(tmp_path / "out" / "commands.csv")
    table = [dict(zip(header, row, strict=True)) for row in rows]
    assert [r["command"] for r in table] == ["Ping", "SetParam", "SetPid", "Ping"]
    assert [r["attempts"] for r in table] == ["2", "1", "1", "1"]
    assert [r["outcome"] for r in table] == ["ack", "nak", "ack", "none"]
    assert table[1]["nak_reason"] == "OUT_OF_RANGE" and table[1]["nak_code"] == "3"
    assert json.loads(table[1]["arguments"]) == {"param_id": 3, "value": 500}
    assert float(table[0]["t_reply_s"]) == 102_000 / 1e9
    assert math.isnan(float(table[3]["t_reply_s"]))
    _, pid = read_csv_table(tmp_path / "out" / "pid.csv")
    assert pid == [["0.000301", "2", "0", "400", "100", "500", "4.0", "0.05"]]
    _, params = read_csv_table(tmp_path / "out" / "params.csv")
    assert params == [["0.000302", "4", "3", "SPEED_LIMIT_DPS", "40", "deg/s"]]
    _, events = read_csv_table(tmp_path / "out" / "events.csv")
    assert [e[2] for e in events] == ["unmatched_ack", "lost"]
    assert summary.rows["commands"] == 4


def test_truncated_recording_exports_up_to_the_cut(tmp_path, recording):
    cut = tmp_path / "cut.eofrec"
    blob = recording.read_bytes()
    cut.write_bytes(blob[: len(blob) * 2 // 3])
    summary = export_npz(cut, tmp_path / "cut.npz")
    assert summary.truncated
    assert "cut off" in summary.describe()
    full = load_npz(export_npz(recording, tmp_path / "full.npz").out)
    part = load_npz(summary.out)
    n = part["attitude/t_us"].shape[0]
    assert 0 < n < full["attitude/t_us"].shape[0]
    assert np.array_equal(part["attitude/t_us"], full["attitude/t_us"][:n])


def test_existing_output_is_kept_unless_forced(tmp_path, recording):
    out = tmp_path / "x.npz"
    export_npz(recording, out)
    before = out.stat().st_ino
    with pytest.raises(ExportError, match="--force"):
        export_npz(recording, out)
    assert out.stat().st_ino == before
    export_npz(recording, out, overwrite=True)
    assert out.stat().st_ino != before and "frames/left" in load_npz(out)
    with pytest.raises(ExportError, match="does not exist"):
        export_csv(recording, tmp_path / "no" / "such" / "dir")


EXPORTS = {"csv": export_csv, "npz": export_npz}


def _user_folder(path: Path) -> Path:
    path.mkdir()
    (path / "notes.txt").write_text("precious")
    return path


def _foreign_tables(path: Path) -> Path:
    """A folder that looks like a CSV export but whose recording.json is someone else's."""
    path.mkdir()
    (path / "flow.csv").write_text("a,b\n1,2\n")
    (path / "recording.json").write_text('{"project": "mine"}')
    return path


def _foreign_npz(path: Path) -> Path:
    """An NPZ with a ``meta/recording_json`` entry that eyes-of-export did not write."""
    np.savez(path, **{"meta/recording_json": np.array('{"project": "mine"}'),
                      "flow/t_us": np.arange(3)})
    return path


def _text_file(path: Path) -> Path:
    path.write_text("precious")
    return path


def _empty_folder(path: Path) -> Path:
    path.mkdir()
    return path


@pytest.mark.parametrize(("fmt", "make"), [
    ("csv", _user_folder), ("csv", _foreign_tables), ("csv", _empty_folder), ("csv", _text_file),
    ("npz", _text_file), ("npz", _foreign_npz), ("npz", _user_folder),
])
def test_overwrite_replaces_nothing_but_an_earlier_export(tmp_path, recording, fmt, make):
    out = make(tmp_path / f"out.{fmt}")
    before = snapshot(tmp_path)
    with pytest.raises(ExportError, match=f"is not an earlier {fmt.upper()} export"):
        EXPORTS[fmt](recording, out, overwrite=True)
    assert snapshot(tmp_path) == before


def test_overwrite_never_replaces_the_recording(tmp_path, recording):
    source = tmp_path / "rec" / "run.eofrec"
    source.parent.mkdir()
    source.write_bytes(recording.read_bytes())
    (tmp_path / "hard.eofrec").hardlink_to(source)
    (tmp_path / "soft.npz").symlink_to(source)
    before = snapshot(tmp_path)
    for out in (source, tmp_path / "hard.eofrec", tmp_path / "soft.npz",
                tmp_path / "rec" / ".." / "rec" / "run.eofrec"):
        with pytest.raises(ExportError, match="is the recording being exported"):
            export_npz(source, out, overwrite=True)
    for out in (source.parent, tmp_path, Path(source.anchor)):
        with pytest.raises(ExportError, match="holds the recording being exported"):
            export_csv(source, out, overwrite=True)
    assert snapshot(tmp_path) == before


def test_links_are_followed_only_to_an_earlier_export(tmp_path, recording):
    mine = export_csv(recording, tmp_path / "mine").out
    user = _user_folder(tmp_path / "user")
    (tmp_path / "to_user").symlink_to(user)
    (tmp_path / "to_nothing").symlink_to(tmp_path / "missing")
    (tmp_path / "to_mine").symlink_to(mine)
    before = snapshot(tmp_path)
    with pytest.raises(ExportError, match="is not an earlier CSV export"):
        export_csv(recording, tmp_path / "to_user", overwrite=True)
    with pytest.raises(ExportError, match="which does not exist"):
        export_csv(recording, tmp_path / "to_nothing", overwrite=True)
    assert snapshot(tmp_path) == before
    inode = mine.stat().st_ino
    export_csv(recording, tmp_path / "to_mine", overwrite=True)
    assert (tmp_path / "to_mine").is_symlink() and mine.stat().st_ino != inode
    assert snapshot(tmp_path)["mine/flow.csv"] == before["mine/flow.csv"]


def _without_marker(meta: dict) -> dict:
    return {k: v for k, v in meta.items() if k not in ("written_by", "export_format")}


def test_exports_written_before_the_marker_are_still_recognised(tmp_path, recording):
    folder = export_csv(recording, tmp_path / "old_csv").out
    meta = json.loads((folder / "recording.json").read_text())
    assert meta["written_by"].startswith("eyes-of-export ") and meta["export_format"] == "csv"
    (folder / "recording.json").write_text(json.dumps(_without_marker(meta), indent=2))
    archive = export_npz(recording, tmp_path / "old.npz").out
    arrays = load_npz(archive)
    old_meta = _without_marker(json.loads(str(arrays["meta/recording_json"])))
    arrays["meta/recording_json"] = np.array(json.dumps(old_meta, sort_keys=True))
    np.savez(archive, **arrays)
    export_csv(recording, folder, overwrite=True)
    export_npz(recording, archive, overwrite=True)
    assert "written_by" in json.loads((folder / "recording.json").read_text())
    assert "written_by" in json.loads(str(load_npz(archive)["meta/recording_json"]))


def test_a_file_named_like_a_partial_export_is_left_alone(tmp_path, recording):
    (tmp_path / "x.npz.partial").write_text("precious")
    _user_folder(tmp_path / "x_csv.partial")
    export_npz(recording, tmp_path / "x.npz")
    export_csv(recording, tmp_path / "x_csv")
    assert (tmp_path / "x.npz.partial").read_text() == "precious"
    assert (tmp_path / "x_csv.partial" / "notes.txt").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "x.npz", "x.npz.partial", "x_csv", "x_csv.partial"]


def test_outputs_naming_no_file_are_refused(tmp_path, recording, monkeypatch):
    work = _user_folder(tmp_path / "work")
    monkeypatch.chdir(work)
    before = snapshot(tmp_path)
    for out in (Path(), Path(".."), Path(os.curdir)):
        with pytest.raises(ExportError, match="is not an earlier CSV export"):
            export_csv(recording, out, overwrite=True)
        with pytest.raises(ExportError, match="is not an earlier NPZ export"):
            export_npz(recording, out, overwrite=True)
    with pytest.raises(ExportError, match="holds the recording"):
        export_npz(recording, Path("/"), overwrite=True)
    assert snapshot(tmp_path) == before


def _is_table(path: Path) -> bool:
    return path.suffix == ".csv"


def _is_metadata(path: Path) -> bool:
    return path.name == "recording.json"


def _is_spool(path: Path) -> bool:
    return path.suffix == ".raw"


def _is_archive(path: Path) -> bool:
    return path.suffix not in (".csv", ".json", ".raw")


def _in_first(wanted, fits: int):
    """A disk that fills ``fits`` bytes into the first write to a file ``wanted`` picks."""
    return lambda disk, out: disk.bytes_before(wanted) + fits


def _in_the_npz_metadata(disk: SmallDisk, out: Path) -> int:
    """A disk that fills while the zip's ``meta/recording_json`` entry is written."""
    with zipfile.ZipFile(out) as archive:
        offset = archive.getinfo("meta/recording_json.npy").header_offset
    return disk.bytes_before(_is_archive) + offset + 60


def _at_the_last_byte(disk: SmallDisk, out: Path) -> int:
    return disk.used - 1


FULL_DISK_POINTS = {
    # where the disk fills: format, the capacity that makes it fill there, the file it fails in
    "csv tables": ("csv", _in_first(_is_table, 100), _is_table),
    "csv metadata": ("csv", _in_first(_is_metadata, 10), _is_metadata),
    "npz spools": ("npz", _in_first(_is_spool, 100), _is_spool),
    "npz zip": ("npz", _in_first(_is_archive, 3000), _is_archive),
    "npz metadata": ("npz", _in_the_npz_metadata, _is_archive),
    "npz last byte": ("npz", _at_the_last_byte, _is_archive),
}


def _capacity(folder: Path, recording: Path, monkeypatch, fmt: str, fill_at) -> int:
    """The capacity ``fill_at`` picks from a dry run of the same export into ``folder``."""
    folder.mkdir()
    dry = SmallDisk()
    with monkeypatch.context() as patch:
        dry.install(patch)
        out = EXPORTS[fmt](recording, folder / f"dry.{fmt}").out
    return fill_at(dry, out)


@pytest.mark.parametrize("replacing", [False, True], ids=["new", "replacing"])
@pytest.mark.parametrize("point", list(FULL_DISK_POINTS))
def test_a_full_disk_leaves_the_folder_as_it_was(tmp_path, recording, monkeypatch, point,
                                                  replacing):
    fmt, fill_at, failing_file = FULL_DISK_POINTS[point]
    capacity = _capacity(tmp_path / "dry", recording, monkeypatch, fmt, fill_at)
    folder = _user_folder(tmp_path / "folder")
    out = folder / f"run.{fmt}"
    if replacing:
        EXPORTS[fmt](recording, out)
    before = snapshot(folder)
    disk = SmallDisk(capacity)
    disk.install(monkeypatch)
    with pytest.raises(OSError) as failure:
        EXPORTS[fmt](recording, out, overwrite=replacing)
    monkeypatch.undo()
    assert failure.value.errno == errno.ENOSPC
    assert disk.failures and failing_file(disk.failures[0]), disk.failures
    assert snapshot(folder) == before


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_a_failed_move_into_place_keeps_the_earlier_export(tmp_path, recording, monkeypatch,
                                                           fmt):
    out = EXPORTS[fmt](recording, tmp_path / f"run.{fmt}").out
    before = snapshot(tmp_path)
    real_rename, real_replace = os.rename, os.replace
    moves_in: list[str] = []

    def failing(move):
        def move_or_fail(src, dst, *args, **kwargs):
            if Path(dst) == out and not moves_in:
                moves_in.append(str(src))
                raise OSError(errno.EIO, "Input/output error")
            return move(src, dst, *args, **kwargs)
        return move_or_fail

    monkeypatch.setattr(os, "rename", failing(real_rename))
    monkeypatch.setattr(os, "replace", failing(real_replace))
    with pytest.raises(OSError, match="Input/output"):
        EXPORTS[fmt](recording, out, overwrite=True)
    monkeypatch.undo()
    assert moves_in and snapshot(tmp_path) == before


def test_an_earlier_export_that_cannot_be_put_back_is_kept(tmp_path, recording, monkeypatch):
    out = export_csv(recording, tmp_path / "run_csv").out
    before = snapshot(out)
    real_rename = os.rename

    def rename_away_only(src, dst, *args, **kwargs):
        if Path(dst) == out:
            raise OSError(errno.EIO, "Input/output error")
        return real_rename(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "rename", rename_away_only)
    monkeypatch.setattr(os, "replace", rename_away_only)
    with pytest.raises(ExportError, match="could not be put back") as refusal:
        export_csv(recording, out, overwrite=True)
    monkeypatch.undo()
    kept = Path(str(refusal.value).rsplit("it is kept in ", 1)[1])
    assert kept.parent.parent == tmp_path and snapshot(kept) == before
    assert not out.exists()


def test_the_comparison_csv_replaces_only_an_earlier_one(tmp_path, recording):
    from eyes_of_gui.recording.exporting import write_output
    from eyes_of_gui.recording.flow_comparison import ANALYSIS_CSV, analyse

    result = analyse(recording)
    mine = tmp_path / "cmp.csv"
    write_output(mine, recording, ANALYSIS_CSV, result.write_csv, overwrite=False)
    user = _text_file(tmp_path / "notes.csv")
    before = snapshot(tmp_path)
    for out, reason in ((user, "is not an earlier comparison CSV"),
                        (recording, "is the recording"),
                        (recording.parent, "holds the recording"), (mine, "--force")):
        with pytest.raises(ExportError, match=reason):
            write_output(out, recording, ANALYSIS_CSV, result.write_csv,
                         overwrite=out is not mine)
    assert snapshot(tmp_path) == before
    inode = mine.stat().st_ino
    write_output(mine, recording, ANALYSIS_CSV, result.write_csv, overwrite=True)
    assert mine.stat().st_ino != inode and snapshot(tmp_path) == before


def test_a_failed_export_leaves_nothing_behind(tmp_path, recording, monkeypatch):
    def broken(self, table, row):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(export_npz_module.NpzSink, "add", broken)
    with pytest.raises(OSError, match="No space"):
        export_npz(recording, tmp_path / "y.npz")
    assert list(tmp_path.iterdir()) == []


def test_default_output_names(tmp_path, recording):
    local = tmp_path / "run.eofrec"
    local.write_bytes(recording.read_bytes())
    assert export_npz(local).out == tmp_path / "run.npz"
    assert export_csv(local).out == tmp_path / "run_csv"
    assert (tmp_path / "run_csv" / "flow.csv").exists()


def test_progress_is_reported_and_can_cancel(tmp_path, recording, monkeypatch):
    from eyes_of_gui.recording import decode

    monkeypatch.setattr(decode, "PROGRESS_STEP_BYTES", 4096)
    seen: list[float] = []
    export_csv(recording, tmp_path / "p", progress=seen.append)
    assert len(seen) > 3 and seen == sorted(seen) and seen[-1] == 1.0 and seen[0] < 0.1

    class CancelledError(Exception):
        pass

    def cancel(fraction: float) -> None:
        if fraction > 0.5:
            raise CancelledError

    with pytest.raises(CancelledError):
        export_npz(recording, tmp_path / "c.npz", progress=cancel)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p"]
