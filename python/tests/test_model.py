"""A sweep of a model file from Python (docs/model-file.md §Sweeps): the model named by a
path from the working directory or given inline, its field axes as dimensions."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

import rotorsweep

# The Jeffcott rotor of docs/model-file.md (its first TOML block).
DOC = Path(__file__).resolve().parents[2] / "docs" / "model-file.md"
JEFFCOTT = DOC.read_text(encoding="utf-8").split("```toml\n")[1].split("```")[0]


def amplitude_um(speed, m=10.0, k=1.0e6, c=200.0, me=1.0e-4):
    """The closed-form imbalance response |X| = me·ω²/|k − m·ω² + i·c·ω| [µm]."""
    return me * speed**2 / math.hypot(k - m * speed**2, c * speed) * 1e6


SPEC = {
    "axes": {"speed": [150.0, 250.0, 400.0], "rub.kr": [0.0, 5.0e6]},
    "integration": {"steps_per_rev": 128, "transient_revs": 100, "sampled_revs": 32},
    "outputs": {"node": "disk", "series": True, "plots": False},
}


def test_a_model_file_named_from_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "jeffcott.toml").write_text(JEFFCOTT, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    ds = rotorsweep.sweep(dict(SPEC, model="jeffcott.toml"), out=tmp_path / "out",
                          backend="cpu", precision="f64", progress=False)
    assert list(ds["p2p_x_um"].dims) == ["speed", "rub.kr"]
    assert ds["rub.kr"].attrs["units"] == "N/m"
    np.testing.assert_array_equal(ds["rub.kr"].values, [0.0, 5.0e6])
    for speed in ds.speed.values:
        for kr in ds["rub.kr"].values:
            got = float(ds["amp_1x_um"].sel(speed=speed, **{"rub.kr": kr}))
            assert abs(got - amplitude_um(speed)) <= 1e-4 * amplitude_um(speed), (speed, kr, got)


def test_a_model_given_inline_and_a_wrong_one_refused(tmp_path):
    import tomllib
    model = tomllib.loads(JEFFCOTT)
    ds = rotorsweep.sweep(dict(SPEC, model=model), out=tmp_path / "inline", backend="cpu",
                          progress=False)
    assert (ds.status.values == "ok").all()
    bad = dict(SPEC, model=model, outputs={"node": "hub", "plots": False})
    with pytest.raises(rotorsweep.RotorsweepError, match='outputs.node = "hub"'):
        rotorsweep.sweep(bad, out=tmp_path / "bad", backend="cpu", progress=False)
    with pytest.raises(rotorsweep.RotorsweepError, match="missing.toml"):
        rotorsweep.sweep(dict(SPEC, model=str(tmp_path / "missing.toml")), out=tmp_path / "m",
                         backend="cpu", progress=False)
