"""The vehicle's dialect: generated from its XML, cached, MAVLink 2, stock-compatible."""

import fnmatch
import os
import stat
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

import autopilot
from autopilot.mavlink import dialect

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def mav():
    return dialect.load_dialect()


def test_load_dialect_gives_a_mavlink2_module_memoised(mav):
    assert mav.WIRE_PROTOCOL_VERSION == "2.0"
    assert dialect.load_dialect() is mav


def test_dialect_has_the_new_message_command_and_enums(mav):
    assert mav.MAVLINK_MSG_ID_F16_CONTROLLER_STATUS == 52500
    assert mav.mavlink_map[52500] is mav.MAVLink_f16_controller_status_message
    assert mav.MAV_CMD_F16_ATTITUDE_TARGET == 52100
    assert mav.enums["MAV_CMD"][52100].name == "MAV_CMD_F16_ATTITUDE_TARGET"
    assert [mav.enums["MAV_CMD"][52100].label[i] for i in (1, 2, 3, 4)] == [
        "Alpha",
        "Beta",
        "Phi",
        "Effective time",
    ]
    assert (mav.F16_CONTROLLER_TSMC, mav.F16_CONTROLLER_BASELINE) == (0, 1)
    assert (
        mav.F16_FLIGHT_MODE_NORMAL,
        mav.F16_FLIGHT_MODE_HOLD,
        mav.F16_FLIGHT_MODE_WINGS_LEVEL,
        mav.F16_FLIGHT_MODE_TRUTH_FEEDBACK,
    ) == (0, 1, 2, 3)
    fields = mav.MAVLink_f16_controller_status_message.fieldnames
    assert fields == [
        "time_usec",
        "controller",
        "mode",
        "target",
        "y_c",
        "e1",
        "s",
        "m1_hat",
        "m2_hat",
        "u1",
        "u2",
        "surface_cmd",
        "rejected_samples",
    ]


def test_new_ids_collide_with_nothing_stock():
    assert 52500 not in stock.mavlink_map
    assert 52100 not in stock.enums["MAV_CMD"]


def test_every_stock_message_is_identical_in_the_dialect(mav):
    """GIVEN both modules WHEN compared THEN ids, fields and crc_extra of stock messages agree."""
    for msg_id, cls in stock.mavlink_map.items():
        ours = mav.mavlink_map[msg_id]
        assert (ours.msgname, ours.fieldnames, ours.crc_extra) == (
            cls.msgname,
            cls.fieldnames,
            cls.crc_extra,
        )


def test_the_new_message_packs_as_mavlink2_and_is_unknown_to_a_stock_parser(mav):
    msg = mav.MAVLink_f16_controller_status_message(
        time_usec=1,
        controller=0,
        mode=0,
        target=[0.1, 0, 0],
        y_c=[0] * 3,
        e1=[0] * 3,
        s=[0] * 3,
        m1_hat=[0] * 3,
        m2_hat=[0] * 3,
        u1=[0] * 3,
        u2=[0] * 3,
        surface_cmd=[0] * 3,
        rejected_samples=7,
    )
    frame = bytes(msg.pack(mav.MAVLink(None, 1, 1)))
    assert frame[0] == 0xFD
    assert int.from_bytes(frame[7:10], "little") == 52500
    rx = stock.MAVLink(None)
    rx.robust_parsing = True
    assert [m.get_type() for m in rx.parse_buffer(frame)] == ["UNKNOWN_52500"]


def test_stock_definitions_come_from_the_installed_pymavlink():
    folder = dialect.stock_definitions_dir()
    assert (folder / "ardupilotmega.xml").is_file()
    names = [p.name for p in dialect.definition_files()]
    assert names[:2] == ["f16_tsmc.xml", "ardupilotmega.xml"]
    assert "common.xml" in names and "csAirLink.xml" in names


def test_a_second_load_uses_the_cache_without_regenerating(tmp_path, monkeypatch):
    """GIVEN an empty cache WHEN the path is asked for twice THEN mavgen ran once."""
    calls = []
    real = dialect.generate_dialect
    monkeypatch.setattr(dialect, "generate_dialect", lambda *a: (calls.append(a), real(*a)))
    first = dialect.cached_dialect_path([tmp_path / "cache"])
    mtime = first.stat().st_mtime_ns
    second = dialect.cached_dialect_path([tmp_path / "cache"])
    assert first == second
    assert len(calls) == 1
    assert second.stat().st_mtime_ns == mtime
    assert first.name == f"f16_tsmc_{dialect.dialect_key()}.py"
    assert [p.name for p in first.parent.iterdir()] == [first.name]  # no build leftovers
    module = dialect.import_dialect(first)
    assert module.MAVLINK_MSG_ID_F16_CONTROLLER_STATUS == 52500


def test_an_unusable_cache_falls_back_to_the_next_folder(tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    path = dialect.cached_dialect_path([blocker / "cache", tmp_path / "fallback"])
    assert path.parent == tmp_path / "fallback"


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX ownership check")
def test_a_world_writable_cache_is_never_imported_from(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    path = dialect.cached_dialect_path([shared, tmp_path / "private"])
    assert path.parent == tmp_path / "private"
    assert not stat.S_IMODE(path.parent.stat().st_mode) & stat.S_IWOTH


def test_default_cache_is_per_user(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    first, fallback = dialect.default_cache_dirs()
    assert first == tmp_path / "f16-tsmc-sitl" / "mavlink"
    assert fallback.parts[-1] == "mavlink"


def test_two_processes_generating_at_once_both_get_a_complete_module(tmp_path):
    """GIVEN an empty cache WHEN two processes load together THEN both import the dialect."""
    code = (
        "import sys; from pathlib import Path; from autopilot.mavlink import dialect; "
        "p = dialect.cached_dialect_path([Path(sys.argv[1])]); "
        "print(dialect.import_dialect(p).MAVLINK_MSG_ID_F16_CONTROLLER_STATUS)"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code, str(tmp_path / "c")],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert [o[0].strip() for o in outs] == ["52500", "52500"]
    assert len(list((tmp_path / "c").iterdir())) == 1


def test_the_key_follows_the_xml(tmp_path):
    changed = tmp_path / "f16_tsmc.xml"
    changed.write_text(dialect.DIALECT_XML.read_text().replace("52500", "52501"))
    assert dialect.dialect_key(changed) != dialect.dialect_key()


def test_mavgen_errors_are_reported(tmp_path):
    """GIVEN an XML whose message id collides with a stock one WHEN generated THEN DialectError."""
    bad = tmp_path / "src" / "f16_tsmc.xml"
    bad.parent.mkdir()
    bad.write_text(dialect.DIALECT_XML.read_text().replace('id="52500"', 'id="11020"'))
    (tmp_path / "out").mkdir()
    with pytest.raises(dialect.DialectError, match="mavgen failed"):
        dialect.generate_dialect(
            bad, dialect.stock_definitions_dir(), tmp_path / "out" / "f16_tsmc.py"
        )


def test_the_xml_ships_with_the_package():
    data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    patterns = data["package-data"].get("autopilot", []) + data["package-data"].get("*", [])
    # (against the package imported: the installed copy in CI, the checkout otherwise)
    package = Path(autopilot.__file__).resolve().parent
    relative = dialect.DIALECT_XML.resolve().relative_to(package).as_posix()
    assert any(fnmatch.fnmatch(relative, p) for p in patterns)
    assert dialect.DIALECT_XML.is_file()
