"""The .tlog reader: damaged records are skipped with resync, counted, and never lose the rest.

The oracle is the log's own layout (8-byte stamp, then a MAVLink frame whose length is in
its header), walked here independently of the reader, on the committed regression run.
"""

from __future__ import annotations

import shutil

import pytest

from autopilot.mavlink import codec
from gcs_tools.gcs import main as gcs_main
from gcs_tools.replay.log_reader import ReadReport, read_tlog

from ...conftest import REPO_ROOT

RUN = REPO_ROOT / "tests" / "data" / "regression_run"
LOG = RUN / "plant_link.tlog"


def _record_offsets(data: bytes) -> list[int]:
    """Start of every record: stamp (8 bytes) + MAVLink 2 frame (12 + payload [+ 13])."""
    offsets, o = [], 0
    while o < len(data):
        offsets.append(o)
        assert data[o + 8] == 0xFD
        o += 8 + 12 + data[o + 9] + (13 if data[o + 10] & 1 else 0)
    assert o == len(data)
    return offsets


def _read(path):
    report = ReadReport(path)
    records = [(stamp, m.get_type()) for stamp, m in read_tlog(path, codec.load_dialect(), report)]
    return records, report


@pytest.fixture(scope="module")
def clean():
    data = LOG.read_bytes()
    records, report = _read(LOG)
    return data, _record_offsets(data), records, report


def test_the_clean_log_reads_every_record_undamaged(clean):
    data, offsets, records, report = clean
    assert len(records) == len(offsets) > 1000
    assert not report.damaged and report.truncated_at is None


def test_a_damaged_length_byte_mid_file_skips_one_record_and_reads_the_rest(clean, tmp_path):
    # GIVEN the log with the length byte of one record in the middle made larger
    data, offsets, records, _ = clean
    k = len(offsets) // 2
    bad = bytearray(data)
    bad[offsets[k] + 9] = (bad[offsets[k] + 9] + 7) % 256
    path = tmp_path / "plant_link.tlog"
    path.write_bytes(bytes(bad))
    # WHEN it is read
    got, report = _read(path)
    # THEN exactly that record is lost, everything after it is read, and it says so
    assert got == records[:k] + records[k + 1 :]
    assert report.damaged and report.bad_frames == 1 and report.resyncs == 1
    assert report.truncated_at is None
    assert f"byte {offsets[k]}" in " ".join(report.notes)


def test_a_payload_bit_flip_skips_only_its_record(clean, tmp_path):
    data, offsets, records, _ = clean
    k = len(offsets) // 3
    bad = bytearray(data)
    bad[offsets[k] + 8 + 10 + 2] ^= 0x10  # a payload byte: the frame checksum fails
    path = tmp_path / "plant_link.tlog"
    path.write_bytes(bytes(bad))
    got, report = _read(path)
    assert got == records[:k] + records[k + 1 :]
    assert report.bad_frames == 1 and report.resyncs == 0 and report.damaged


def test_junk_between_records_is_skipped_byte_for_byte(clean, tmp_path):
    data, offsets, records, _ = clean
    k = len(offsets) // 4
    junk = bytes([0xFD, 0x09, 0x00]) + bytes(range(40))
    path = tmp_path / "plant_link.tlog"
    path.write_bytes(data[: offsets[k]] + junk + data[offsets[k] :])
    got, report = _read(path)
    assert got == records
    assert report.resyncs == 1 and report.skipped_bytes == len(junk)


def test_a_cut_short_tail_is_truncation_not_damage(clean, tmp_path):
    data, offsets, records, _ = clean
    path = tmp_path / "plant_link.tlog"
    path.write_bytes(data[: offsets[-1] + 15])
    got, report = _read(path)
    assert got == records[:-1]
    assert report.truncated_at == offsets[-1] and not report.damaged


def test_replay_and_report_refuse_a_damaged_log_unless_allowed(clean, tmp_path, capsys):
    # GIVEN a copy of the run with one damaged record in its plant log
    data, offsets, _, _ = clean
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    bad = bytearray(data)
    bad[offsets[len(offsets) // 2] + 9] ^= 0x40
    (run / "plant_link.tlog").write_bytes(bytes(bad))
    # WHEN replayed and reported without --allow-damage THEN both exit non-zero naming it
    assert gcs_main(["replay", str(run)]) != 0
    err = capsys.readouterr().err
    assert "damaged" in err and "plant_link.tlog" in err
    assert gcs_main(["report", str(run), "--out", str(tmp_path / "rep")]) != 0
    err = capsys.readouterr().err
    assert "damaged" in err and "plant_link.tlog" in err
    assert not (tmp_path / "rep").exists()
    # AND with --allow-damage the report is written from what could be read
    assert gcs_main(["report", str(run), "--out", str(tmp_path / "rep"), "--allow-damage"]) == 0
    assert (tmp_path / "rep" / "metrics_table.json").exists()
