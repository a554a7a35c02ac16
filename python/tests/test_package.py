"""The package as a user meets it: the command it installed, xarray's own entry points, the
DataTree, lazy arrays, CF attributes, and the commands from Python. Every directory is
written by the real command."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import rotorsweep

RAMP = {
    "preset": "paper_printed",
    "ramp": {"from": 900.0, "to": 1500.0, "bin_width": 50.0},
    "axes": {"ramp_rate": [400.0], "kt": [2.5e7], "kr": [0.0, 1.25e8]},
    "integration": {"steps_per_rev": 128, "transient_revs": 30},
    "outputs": {"series": True, "series_samples_per_rev": 16, "casing_acceleration": True, "plots": False},
    "assessment": {"operating_range": [1100.0, 1300.0], "machine_group": 2},
}
STARTS = {
    "preset": "paper_printed",
    "axes": {"speed": [1000.0, 1500.0, 1800.0], "kt": [2.5e7], "kr": [1.25e8]},
    "initial": {"samples": 3},
    "integration": {"steps_per_rev": 128, "transient_revs": 30, "sampled_revs": 20},
    "outputs": {"lyapunov": True, "plots": False},
}
CONTINUATION = {
    "preset": "paper_literal_friction",
    "axes": {"speed": {"start": 1850.0, "stop": 1975.0, "num": 6}, "kr": [6.8e7], "kt": [2.5e7]},
    "continuation": {"axis": "speed", "direction": "both"},
    "integration": {"transient_revs": 60, "sampled_revs": 100},
    "outputs": {"plots": False},
}


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("dirs")
    out = {}
    for name, spec in [("ramp", RAMP), ("starts", STARTS), ("continuation", CONTINUATION)]:
        rotorsweep.sweep(spec, out=root / name, backend="cpu", progress=False)
        out[name] = root / name
    return out


def test_the_command_comes_with_the_package(monkeypatch):
    if "ROTORSWEEP_BIN" not in os.environ:
        # Installed by pip into this environment's scripts, found without PATH.
        found = Path(rotorsweep.find_binary())
        assert found.parent == Path(sysconfig.get_path("scripts")), found
    version = subprocess.run([sys.executable, "-m", "rotorsweep", "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and version.stdout.startswith("rotorsweep "), version.stderr
    monkeypatch.setenv("ROTORSWEEP_BIN", "/somewhere/else/rotorsweep")
    assert rotorsweep.find_binary() == "/somewhere/else/rotorsweep", "ROTORSWEEP_BIN overrides"


def test_xarray_opens_a_directory_with_the_rotorsweep_engine(dirs):
    assert "rotorsweep" in xr.backends.list_engines()
    for d in dirs.values():
        ours = rotorsweep.open_dataset(d)
        xr.testing.assert_identical(xr.open_dataset(d, engine="rotorsweep"), ours)
        # A directory is recognised without naming the engine.
        xr.testing.assert_identical(xr.open_dataset(d), ours)
        xr.testing.assert_identical(rotorsweep.open(d), ours)
    ds = xr.open_dataset(dirs["ramp"], engine="rotorsweep", drop_variables=["status", "casing_ax_m_s2"])
    assert "status" not in ds and "casing_ax_m_s2" not in ds
    assert "peak_p2p_x_um" in ds and "casing_ay_m_s2" in ds


def test_the_datatree_has_the_instances_at_its_root_and_each_table_as_a_child(dirs):
    flat = rotorsweep.open_dataset(dirs["ramp"])
    tree = rotorsweep.open_datatree(dirs["ramp"])
    assert set(tree.children) == {"series", "casing", "runup", "criticals"}
    assert not [v for v in tree.ds.data_vars if v.startswith(("bin_", "series_", "critical_"))]
    np.testing.assert_array_equal(tree["runup"]["amp_1x_um"].values, flat.bin_amp_1x_um.values)
    np.testing.assert_array_equal(tree["casing"]["ax_m_s2"].values, flat.casing_ax_m_s2.values)
    np.testing.assert_array_equal(tree["criticals"]["af"].values, flat.critical_af.values)
    assert tree["criticals"].sizes["critical"] == flat.sizes["critical"] > 0
    # Every coordinate of the flat Dataset is in the tree, at the root or in its group.
    in_tree = {c for node in tree.subtree for c in node.ds.coords}
    assert set(flat.coords) <= in_tree, set(flat.coords) - in_tree
    np.testing.assert_array_equal(tree["runup"]["speed_bin_edges"].values, flat.speed_bin_edges.values)
    # The children see the root's grid coordinates.
    assert list(tree["runup"]["amp_1x_um"].dims) == ["ramp_rate", "kt", "kr", "speed_bin"]
    np.testing.assert_array_equal(tree["runup"]["kr"].values, [0.0, 1.25e8])
    # The spec and the integration as attributes, leaf by leaf.
    manifest = json.loads((dirs["ramp"] / "manifest.json").read_text())
    assert tree.attrs["integration.steps_per_rev"] == manifest["integration"]["steps_per_rev"] == 128
    np.testing.assert_array_equal(tree.attrs["spec.axes.kr"], [0.0, 1.25e8])
    assert tree.attrs["spec.assessment.machine_group"] == 2
    assert tree.attrs["spec.preset"] == "paper_printed"
    xr.testing.assert_identical(xr.open_datatree(dirs["ramp"], engine="rotorsweep"), tree)

    starts = rotorsweep.open_datatree(dirs["starts"])
    assert {"poincare", "initial", "attractors"} <= set(starts.children)
    assert list(starts["poincare"]["x_um"].dims) == ["speed", "kt", "kr", "sample", "rev"]
    assert starts["initial"]["initial_state"].sizes["state"] == 34
    flat = rotorsweep.open_dataset(dirs["starts"])
    np.testing.assert_array_equal(starts["attractors"]["count"].values, flat.attractor_count.values)

    jumps = rotorsweep.open_datatree(dirs["continuation"])["jumps"]
    assert "jump" in jumps.coords and list(jumps.coords["jump"].values) == [0]
    assert float(jumps["from_speed_rad_s"][0]) == 1875.0


def test_the_dataset_and_the_datatree_save_to_netcdf_and_read_back(dirs, tmp_path):
    pytest.importorskip("h5netcdf")
    tree = rotorsweep.open_datatree(dirs["ramp"])
    path = tmp_path / "ramp.nc"
    tree.to_netcdf(path, engine="h5netcdf")
    back = xr.open_datatree(path, engine="h5netcdf")
    for node in tree.subtree:
        for name, v in node.ds.variables.items():
            got = back[node.path].ds[name]
            np.testing.assert_array_equal(got.values, v.values, err_msg=f"{node.path} {name}")
            assert got.attrs.get("units") == v.attrs.get("units")
            assert got.attrs["long_name"] == v.attrs["long_name"]
    assert back.attrs["integration.steps_per_rev"] == 128
    flat = rotorsweep.open_dataset(dirs["starts"])
    flat.to_netcdf(tmp_path / "starts.nc", engine="h5netcdf")
    xr.testing.assert_equal(xr.open_dataset(tmp_path / "starts.nc", engine="h5netcdf").load(), flat.load())


def test_every_variable_and_coordinate_has_a_long_name_and_its_manifests_unit(dirs):
    for d in dirs.values():
        manifest = json.loads((d / "manifest.json").read_text())
        ds = rotorsweep.open_dataset(d)
        for name, v in ds.variables.items():
            assert v.attrs.get("long_name"), f"{d.name}: {name} has no long_name"
            assert v.attrs["long_name"] != name, f"{d.name}: {name}'s long_name is its name"
            if v.dtype.kind in "fiu":
                assert v.attrs.get("units"), f"{d.name}: {name} has no units"
        # The instances' columns: the manifest's unit and long name, "1" for a pure number.
        units, long_names = manifest["units"]["instances.csv"], manifest["long_names"]["instances.csv"]
        for column, unit in units.items():
            if column not in ds or ds[column].dtype.kind not in "fiu":
                continue
            assert ds[column].attrs["units"] == (unit or "1"), column
            assert ds[column].attrs["long_name"] == long_names[column], column
    ramp = rotorsweep.open_dataset(dirs["ramp"])
    assert ramp.bin_amp_1x_um.attrs == {
        "long_name": "1X amplitude of the disk x",
        "units": "µm",
        "description": "runup.csv: order-tracked per speed bin",
    }
    assert ramp.casing_ax_m_s2.attrs["units"] == "m/s^2"
    assert ramp.critical_af.attrs["units"] == "1" and ramp.critical_af.attrs["long_name"] == "amplification factor"
    assert ramp.bin_zone_casing.attrs["long_name"].startswith("casing vibration zone")
    assert "units" not in ramp.bin_zone_casing.attrs  # a label, not a quantity


def test_an_array_is_checked_against_its_checksum_when_first_read(dirs, tmp_path):
    d = tmp_path / "edited"
    shutil.copytree(dirs["ramp"], d)
    series = bytearray((d / "series.npy").read_bytes())
    series[len(series) // 2] ^= 0x40  # same size, one bit changed
    (d / "series.npy").write_bytes(bytes(series))
    ds = rotorsweep.open_dataset(d)  # the header is fine: opening reads nothing more
    assert float(ds.bin_amp_1x_um.isel(speed_bin=3, kr=0, kt=0, ramp_rate=0)) > 0
    with pytest.raises(rotorsweep.RotorsweepError, match="series.npy differs from the checksum"):
        ds.series_x_um.values
    # A truncated array is refused on open.
    (d / "casing.npy").write_bytes((d / "casing.npy").read_bytes()[:-8])
    with pytest.raises(rotorsweep.RotorsweepError, match="casing.npy.*truncated"):
        rotorsweep.open_dataset(d)


LAZY = textwrap.dedent(
    """
    import json, sys
    import numpy as np, xarray as xr, rotorsweep
    def rss():
        for line in open("/proc/self/status"):
            if line.startswith("VmRSS"):
                return int(line.split()[1]) * 1024
    base = rss()
    ds = xr.open_dataset(sys.argv[1], engine="rotorsweep")
    opened = rss()
    cell = float(ds.poincare_x_um.isel(speed=37, kt=0, kr=512, rev=9))
    print(json.dumps({"open": opened - base, "cell": rss() - base, "value": cell}))
    """
)


def test_opening_a_large_sweep_reads_its_arrays_lazily(tmp_path):
    # 10^5 instances (100 speeds x 1000 kr): poincare.npy is 102 MB.
    spec = {
        "preset": "paper_printed",
        "axes": {"speed": {"start": 800.0, "stop": 1200.0, "num": 100}, "kt": [2.5e7],
                 "kr": {"start": 0.0, "stop": 1e8, "num": 1000}},
        "integration": {"steps_per_rev": 64, "transient_revs": 1, "sampled_revs": 64, "settle": "off"},
        "outputs": {"plots": False},
    }
    d = tmp_path / "big"
    rotorsweep.run_command(["sweep", _toml(tmp_path, spec), "--out", d, "--backend", "cpu"], progress=False)
    size = (d / "poincare.npy").stat().st_size
    assert size > 100e6
    out = subprocess.run([sys.executable, "-c", LAZY, str(d)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    measured = json.loads(out.stdout)
    # Open: the instances table (10^5 rows of ~20 numbers and labels), not the arrays.
    assert measured["open"] < 64e6, measured
    # One Poincaré value: its checksum read the file through, a page of it mapped.
    assert measured["cell"] - measured["open"] < 4e6, measured
    expected = np.load(d / "poincare.npy", mmap_mode="r")[37 * 1000 + 512, 9, 0]
    assert measured["value"] == float(expected)


def _toml(tmp_path, spec) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(rotorsweep.to_toml(spec))
    return path


def test_simulate_verify_and_plot_from_python(dirs, tmp_path):
    sim = rotorsweep.simulate(tmp_path / "sim", speed=1000.0, kt=2.5e7, kr=0.0, method="rk4", t_end=0.3,
                              progress=False)
    assert sim.series_x_um.dims == ("t",) and sim.t.attrs["units"] == "s"
    assert sim.attrs["speed_rad_s"] == 1000.0
    assert float(sim.spectrum_amp_x_um.max()) > 1.0
    with pytest.raises(rotorsweep.RotorsweepError, match="--kt"):
        rotorsweep.simulate(tmp_path / "bad", speed=1000.0, kt="stiff", progress=False)

    ledger = rotorsweep.verify(dirs["starts"], samples=3)
    assert len(ledger) == 3 and ledger.index.name == "index"
    assert ledger["agrees"].all(), ledger["reason"].tolist()
    assert ledger.attrs["passed"] is True
    assert {"p2p_x_stored", "p2p_x_reference", "lambda_twin", "regime"} <= set(ledger.columns)
    # A tampered value: the ledger says so (and check=True raises the command's verdict).
    d = tmp_path / "tampered"
    shutil.copytree(dirs["starts"], d)
    text = (d / "instances.csv").read_text().splitlines()
    header = text[0].split(",")
    row = text[1].split(",")
    k = header.index("p2p_x_um")
    row[k] = repr(float(row[k]) * 1.5)
    text[1] = ",".join(row)
    (d / "instances.csv").write_text("\n".join(text) + "\n")
    tampered = rotorsweep.verify(d, instances=[0])
    assert not tampered.loc[0, "agrees"] and "p2p_x_um" in tampered.loc[0, "reason"]
    with pytest.raises(rotorsweep.RotorsweepError):
        rotorsweep.verify(d, instances=[0], check=True)
    with pytest.raises(rotorsweep.RotorsweepError, match="no-such"):
        rotorsweep.verify(tmp_path / "no-such")

    paths = rotorsweep.plot(dirs["ramp"], kind="bode")
    assert paths and all(p.is_file() and p.parent == dirs["ramp"] / "plots" for p in paths)
    assert {p.suffix for p in paths} == {".png", ".svg"}
    with pytest.raises(rotorsweep.RotorsweepError, match="kind"):
        rotorsweep.plot(dirs["ramp"], kind="no-such-kind")


def test_progress_is_a_tqdm_bar_where_tqdm_is_installed(tmp_path, capfd):
    pytest.importorskip("tqdm")
    spec = {"preset": "paper_printed", "axes": {"speed": {"start": 800.0, "stop": 1400.0, "num": 8}},
            "integration": {"steps_per_rev": 128, "transient_revs": 30, "sampled_revs": 20},
            "outputs": {"plots": False}}
    rotorsweep.sweep(spec, out=tmp_path / "bar", backend="cpu", extra_args=["--batch-size", "2"])
    err = capfd.readouterr().err
    assert "rotorsweep: 100%" in err and "%|" in err, err  # tqdm's bar
    assert "% of the instance-steps" not in err, "the lines became the bar"
    assert "done in" in err, "the command's other lines still shown"
    rotorsweep.sweep(spec, out=tmp_path / "lines", backend="cpu", progress="lines")
    assert "% of the instance-steps" in capfd.readouterr().err
    with pytest.raises(rotorsweep.RotorsweepError, match="progress="):
        rotorsweep.sweep(spec, out=tmp_path / "x", backend="cpu", progress="loud")
