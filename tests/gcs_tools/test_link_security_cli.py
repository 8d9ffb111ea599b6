"""The command lines of link security: key files, and a flight computer that needs a choice."""

import hashlib
import stat

import pytest

from autopilot.__main__ import NO_KEY_MESSAGE
from autopilot.__main__ import main as autopilot_main
from gcs_tools.gcs import main as gcs_main
from simlink.signing import read_key


def test_keygen_writes_a_random_key_readable_by_its_owner_only(tmp_path, capsys):
    # GIVEN no key file WHEN f16-gcs keygen FILE, twice into two files
    a, b = tmp_path / "a.key", tmp_path / "b.key"
    assert gcs_main(["keygen", str(a)]) == 0
    assert gcs_main(["keygen", str(b)]) == 0
    # THEN each holds a 32-byte key, mode 0600, and the two differ
    assert stat.S_IMODE(a.stat().st_mode) == 0o600
    assert len(read_key(a)) == 32 and read_key(a) != read_key(b)
    assert "mode 0600" in capsys.readouterr().out
    # AND an existing key is never overwritten
    before = a.read_text()
    assert gcs_main(["keygen", str(a)]) == 1
    assert a.read_text() == before
    assert "refusing to overwrite" in capsys.readouterr().err


def test_keygen_with_a_passphrase_writes_mavproxys_key(tmp_path):
    # GIVEN a passphrase WHEN keygen --passphrase THEN the key is sha256(passphrase)
    path = tmp_path / "mp.key"
    assert gcs_main(["keygen", str(path), "--passphrase", "WORD"]) == 0
    assert read_key(path) == hashlib.sha256(b"WORD").digest()


def test_a_ground_station_command_with_a_key_readable_by_others_is_refused(tmp_path, capsys):
    path = tmp_path / "open.key"
    path.write_text("00" * 32 + "\n")
    path.chmod(0o644)
    assert gcs_main(["monitor", "--once", "--signing-key", str(path)]) == 1
    assert "chmod 600" in capsys.readouterr().err


def test_the_flight_computer_needs_a_key_or_insecure(capsys):
    # GIVEN neither --signing-key nor --insecure WHEN f16-autopilot run
    # THEN it does not start, and one line names both options
    assert autopilot_main(["run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == NO_KEY_MESSAGE and "\n" not in err
    assert "--signing-key FILE" in err and "--insecure" in err


def test_the_flight_computer_refuses_both_a_key_and_insecure(tmp_path, capsys):
    path = tmp_path / "k.key"
    assert gcs_main(["keygen", str(path)]) == 0
    assert autopilot_main(["run", "--signing-key", str(path), "--insecure"]) == 2
    assert "exclude each other" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--signing-key", "--plant-signing-key"])
def test_a_missing_key_file_is_one_line_naming_it(tmp_path, capsys, option):
    missing = tmp_path / "none.key"
    argv = ["run", option, str(missing)] + (["--insecure"] if option != "--signing-key" else [])
    assert autopilot_main(argv) == 2
    err = capsys.readouterr().err
    assert f"{missing}: no such signing key file" in err
