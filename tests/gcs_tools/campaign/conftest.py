from pathlib import Path

import pytest

SPEC = """
name = "tiny"
kind = "sample"

[base]
scenario = "paper"
controllers = ["tsmc", "baseline"]
feedback = "truth"
uncertainty = "on"

[fixed]
"scenario.duration_s" = 2.0

[sampling]
method = "lhs"
n = 2
seed = 1

[[dimension]]
name = "plant.uncertainty.coefficient_amplitude"
low = 0.0
high = 0.8
units = "-"

[[dimension]]
name = "mismatch.mass_ratio"
low = 0.9
high = 1.1
units = "-"

[pass]
e1_rms_deg = [2.0, 2.0, 5.0]
"""


@pytest.fixture
def spec_text() -> str:
    return SPEC


@pytest.fixture
def spec_file(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(SPEC)
    return path
