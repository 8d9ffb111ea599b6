"""The campaign spec is strict: every error names the file and the dotted key."""

from pathlib import Path

import pytest

from gcs_tools.campaign.spec import CampaignSpecError, load_spec


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def test_the_shipped_campaigns_load():
    # GIVEN the four shipped specs WHEN loaded THEN each is valid and of its kind
    root = Path(__file__).resolve().parents[3] / "configs" / "campaigns"
    kinds = {p.stem: load_spec(p).kind for p in root.glob("*.toml")}
    assert kinds == {
        "envelope": "sample",
        "robustness": "sample",
        "worst_case": "search",
        "fair_tuning": "tuning",
    }
    assert load_spec(root / "robustness.toml").sampling.n >= 1000
    assert load_spec(root / "envelope.toml").sampling.n == 14 * 8


def test_an_unknown_key_is_named_with_the_file(tmp_path, spec_text):
    path = _write(tmp_path, spec_text.replace("seed = 1", "seed = 1\nsamples = 3"))
    with pytest.raises(CampaignSpecError) as err:
        load_spec(path)
    assert str(err.value) == f"{path}: 'sampling.samples' is not a known key"


def test_a_missing_key_is_named_with_the_file(tmp_path, spec_text):
    path = _write(tmp_path, spec_text.replace('units = "-"\n', "", 1))
    with pytest.raises(CampaignSpecError) as err:
        load_spec(path)
    assert str(err.value) == f"{path}: 'dimension[0].units' is missing"


def test_an_unknown_parameter_and_wrong_units_are_refused(tmp_path, spec_text):
    path = _write(tmp_path, spec_text.replace('"mismatch.mass_ratio"', '"mismatch.mass"'))
    with pytest.raises(CampaignSpecError, match=r"'dimension\[1\].name' 'mismatch.mass' is not"):
        load_spec(path)
    text = spec_text + '\n[[dimension]]\nname = "scenario.airspeed_m_s"\nlow = 150.0\n'
    text += 'high = 250.0\nunits = "kt"\n'
    path = _write(tmp_path, text)
    with pytest.raises(CampaignSpecError, match=r"'dimension\[2\].units' of .* must be 'm/s'"):
        load_spec(path)


def test_a_grid_needs_levels_and_a_bad_type_is_named(tmp_path, spec_text):
    path = _write(tmp_path, spec_text.replace('method = "lhs"\nn = 2', 'method = "grid"'))
    with pytest.raises(CampaignSpecError, match=r"'dimension\[0\].levels' is missing"):
        load_spec(path)
    path = _write(tmp_path, spec_text.replace("n = 2", 'n = "two"'))
    with pytest.raises(CampaignSpecError, match=r"'sampling.n' must be int"):
        load_spec(path)
