"""rotorsweep.open and rotorsweep.sweep on every kind of results directory, written by the
real command (ROTORSWEEP_BIN, or the checkout's release build)."""

import csv
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rotorsweep

BASE = {
    "preset": "paper_printed",
    "integration": {"steps_per_rev": 128, "transient_revs": 30, "sampled_revs": 20},
}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def run(*args):
    out = subprocess.run([rotorsweep.find_binary(), *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out


@pytest.fixture(scope="module")
def speed_sweep(tmp_path_factory):
    spec = dict(
        BASE,
        axes={"speed": {"start": 600.0, "stop": 1400.0, "num": 5}, "kt": [2.5e6, 2.5e7], "kr": [0.0, 2.5e7]},
        outputs={"series": True, "series_samples_per_rev": 16, "lyapunov": True, "plots": False},
    )
    out = tmp_path_factory.mktemp("speed") / "out"
    ds = rotorsweep.sweep(spec, out=out, backend="cpu", progress=False)
    return out, ds


def test_a_constant_speed_sweep_has_its_axes_as_dimensions_in_grid_order(speed_sweep):
    out, ds = speed_sweep
    assert list(ds["p2p_x_um"].dims) == ["speed", "kt", "kr"]
    assert ds.sizes["rev"] == 20 and ds.sizes["t"] == 20 * 16
    np.testing.assert_array_equal(ds.speed.values, np.linspace(600.0, 1400.0, 5))
    np.testing.assert_array_equal(ds.kt.values, [2.5e6, 2.5e7])
    assert ds.speed.attrs["units"] == "rad/s" and ds.kt.attrs["units"] == "N/m"
    assert ds.p2p_x_um.attrs["units"] == "µm"
    assert ds.attrs["backend"] == "cpu" and ds.attrs["precision"] == "f32"
    assert "speed" in ds.attrs["spec"]


def test_a_value_through_the_dataset_is_the_one_in_instances_csv(speed_sweep):
    out, ds = speed_sweep
    table = rows(out / "instances.csv")
    for r in table:
        cell = ds.sel(speed=float(r["speed_rad_s"]), kt=float(r["kt"]), kr=float(r["kr"]))
        assert int(cell.index) == int(r["index"])
        assert float(cell.p2p_x_um) == float(r["p2p_x_um"])
        assert float(cell.lyapunov_per_rev) == float(r["lyapunov_per_rev"])
        assert str(cell["class"].values) == r["class"]
        assert str(cell.status.values) == r["status"]
    # The arrays: instance 7's Poincaré x and series, as the NPY files hold them.
    g = 7
    i = np.unravel_index(g, (5, 2, 2))
    points = np.load(out / "poincare.npy")
    series = np.load(out / "series.npy")
    np.testing.assert_array_equal(ds.poincare_x_um.values[i], points[g, :, 0])
    np.testing.assert_array_equal(ds.series_y_um.values[i], series[g, :, 1])


def test_a_cell_selects_by_nearest_speed(speed_sweep):
    _, ds = speed_sweep
    cell = ds.sel(speed=1010.0, kr=2.5e7, kt=2.5e7, method="nearest")
    assert float(cell.speed) == 1000.0


def test_initial_condition_samples_and_their_attractors(tmp_path):
    spec = dict(
        BASE,
        axes={"speed": [1047.6], "kr": [6.77e7], "kt": [2.5e7]},
        initial={"samples": 4, "seed": 1},
        outputs={"lyapunov": True, "plots": False},
    )
    spec["preset"] = "paper_literal_friction"
    ds = rotorsweep.sweep(spec, out=tmp_path / "s", backend="cpu", progress=False)
    assert list(ds.p2p_x_um.dims) == ["speed", "kr", "kt", "sample"]
    assert ds.sizes["state"] == 34
    table = rows(tmp_path / "s" / "attractors.csv")
    assert ds.sizes["attractor_id"] == len(table)
    for r in table:
        a = ds.sel(attractor_id=int(r["attractor"])).isel(speed=0, kr=0, kt=0)
        assert float(a.attractor_fraction) == float(r["fraction"])
        assert str(a.attractor_class.values) == r["class"]
    # Every instance's attractor id is one of the table's.
    assert set(np.unique(ds.attractor.values)) <= set(range(len(table)))


def test_each_instance_is_labelled_from_its_own_window(tmp_path):
    # Instances that settle at different revolutions (75, 64) and ones that do not (150).
    spec = {
        "preset": "paper_literal_friction",
        "axes": {"speed": [600.0, 1000.0, 1111.111], "kt": [2.5e7], "kr": [1.076e7, 5.8085e7]},
        "integration": {"steps_per_rev": 256, "transient_revs": 150, "sampled_revs": 40},
        "outputs": {"lyapunov": True, "series": True, "series_samples_per_rev": 16, "plots": False},
    }
    ds = rotorsweep.sweep(spec, out=tmp_path / "s", backend="cpu", progress=False)
    table = rows(tmp_path / "s" / "instances.csv")
    starts = {int(r["settled_rev"]) for r in table}
    assert len(starts) >= 2 and 150 in starts, starts
    for r in table:
        cell = ds.sel(speed=float(r["speed_rad_s"]), kr=float(r["kr"])).isel(kt=0)
        start = int(r["settled_rev"])
        # The k-th section (from 1) at revolution start + k of the run.
        np.testing.assert_array_equal(cell.section_rev.values, start + np.arange(1, 41))
        # The j-th series sample (from 1) at (start + j/16) revolutions of 2π/ω seconds.
        expected = (start + np.arange(1, 641) / 16) * 2 * np.pi / float(r["speed_rad_s"])
        np.testing.assert_allclose(cell.series_t_s.values, expected, rtol=1e-15)
    assert ds.rev.values.tolist() == list(range(1, 41))


def test_escapes_and_the_survival_curve_per_point(tmp_path):
    spec = dict(
        BASE,
        axes={"speed": [1047.6], "kr": [6.8e7], "kt": [2.5e7]},
        initial={"samples": 24, "seed": 1, "disk_um": 60.0, "disk_mm_s": 100.0},
        integration={"steps_per_rev": 256, "transient_revs": 100, "sampled_revs": 150},
        outputs={"lyapunov": True, "plots": False},
    )
    spec["preset"] = "paper_literal_friction"
    ds = rotorsweep.sweep(spec, out=tmp_path / "s", backend="cpu", progress=False)
    (e,) = rows(tmp_path / "s" / "escapes.csv")
    cell = ds.isel(speed=0, kr=0, kt=0)
    assert int(cell.escape_at_risk) == int(e["at_risk"]) > 0
    assert float(cell.escape_rate_per_rev) == float(e["escape_rate_per_rev"])
    assert ds.escape_rate_per_rev.attrs["units"] == "1/rev"
    curve = rows(tmp_path / "s" / "survival.csv")
    assert ds.survival_rev.values.tolist() == [float(r["rev"]) for r in curve]
    np.testing.assert_array_equal(cell.survival.values, [float(r["survival"]) for r in curve])
    np.testing.assert_array_equal(cell.survival_chaotic.values, [float(r["chaotic"]) for r in curve])
    # late_escape as booleans, one per start.
    late = [r["late_escape"] == "true" for r in rows(tmp_path / "s" / "instances.csv")]
    assert cell.late_escape.dtype == bool and cell.late_escape.values.tolist() == late
    tree = rotorsweep.open_datatree(tmp_path / "s")
    assert "at_risk" in tree["escapes"] and "survival" in tree["survival"]
    assert "rate_per_rev" not in tree["escapes"] and "escape_rate_per_rev" in tree["escapes"]


def test_a_continuation_has_a_branch_dimension_and_its_jumps(tmp_path):
    # A real hysteresis (tests/multistability.rs, checked there with 10x the transient):
    # the printed friction sign, kt 2.5e7, kr 6.8e7; the branches part over 1875-1975 rad/s.
    spec = {
        "preset": "paper_literal_friction",
        "axes": {"speed": {"start": 1850.0, "stop": 1975.0, "num": 6}, "kr": [6.8e7], "kt": [2.5e7]},
        "continuation": {"axis": "speed", "direction": "both"},
        "integration": {"transient_revs": 60, "sampled_revs": 100},
        "outputs": {"plots": False},
    }
    ds = rotorsweep.sweep(spec, out=tmp_path / "c", backend="cpu", progress=False)
    assert list(ds.p2p_x_um.dims) == ["speed", "kr", "kt", "branch"]
    assert list(ds.branch.values) == ["up", "down"]
    table = rows(tmp_path / "c" / "instances.csv")
    for r in table:
        cell = ds.sel(speed=float(r["speed_rad_s"]), branch=r["branch"]).isel(kr=0, kt=0)
        assert float(cell.p2p_x_um) == float(r["p2p_x_um"])
    # The one jump, as hysteresis.csv holds it, with its units.
    assert ds.sizes["jump"] == 1
    jumps = rows(tmp_path / "c" / "hysteresis.csv")
    assert [(j["from_speed_rad_s"], j["to_speed_rad_s"]) for j in jumps] == [("1875", "1975")]
    jump = ds.isel(jump=0)
    assert float(jump.jump_from_speed_rad_s) == 1875.0 and float(jump.jump_to_speed_rad_s) == 1975.0
    assert ds.jump_from_speed_rad_s.attrs["units"] == "rad/s"
    assert float(jump.jump_up_p2p_x_um) == float(jumps[0]["up_p2p_x_um"])
    assert float(jump.jump_down_p2p_x_um) == float(jumps[0]["down_p2p_x_um"])
    assert ds.jump_up_p2p_x_um.attrs["units"] == "µm"
    # The row's branches really differ there: the up orbit is the small one.
    assert float(jump.jump_up_p2p_x_um) < 0.5 * float(jump.jump_down_p2p_x_um)


def test_criticals_come_with_their_margins_and_units(tmp_path):
    spec = {
        "preset": "paper_printed",
        "ramp": {"from": 600.0, "to": 2200.0, "bin_width": 10.0},
        "axes": {"ramp_rate": [500.0], "kt": [2.5e7], "kr": [0.0, 2.5e7]},
        "integration": {"steps_per_rev": 128, "transient_revs": 50},
        "assessment": {"operating_range": [1400.0, 1800.0]},
        "outputs": {"plots": False},
    }
    ds = rotorsweep.sweep(spec, out=tmp_path / "r", backend="cpu", progress=False)
    table = rows(tmp_path / "r" / "criticals.csv")
    assert ds.sizes["critical"] == len(table) >= 2
    for k, r in enumerate(table):
        c = ds.isel(critical=k)
        assert int(c.critical_index) == int(r["index"])
        assert float(c.critical_speed_rad_s) == float(r["speed_rad_s"])
        assert str(c.critical_passes.values) == r["passes"]
        assert str(c.critical_band.values) == r["band"]
        if r["af"]:
            assert float(c.critical_af) == float(r["af"])
    assert ds.critical_speed_rad_s.attrs["units"] == "rad/s"
    assert ds.critical_sm_actual_pct.attrs["units"] == "%"
    assert set(ds.critical_passes.values.tolist()) >= {"true", "false"}
    # The full spectrum's and the zones' columns of each speed bin, with their units.
    bins = rows(tmp_path / "r" / "runup.csv")
    assert set(ds.bin_whirl.values.ravel().tolist()) <= {"forward", "backward", "mixed", ""}
    assert ds.bin_fwd_1x_um.attrs["units"] == "µm"
    first = ds.isel(kr=0, ramp_rate=0, kt=0, speed_bin=0)
    assert str(first.bin_zone_shaft.values) == bins[0]["zone_shaft"]
    assert float(first.bin_bwd_1x_um) == float(bins[0]["bwd_1x_um"])


def test_a_run_up_has_its_speed_bins(tmp_path):
    spec = dict(
        BASE,
        ramp={"from": 1000.0, "to": 1300.0, "bin_width": 20.0},
        axes={"ramp_rate": [200.0, 2000.0], "kt": [2.5e7], "kr": [2.5e7]},
        outputs={"series": True, "series_samples_per_rev": 16, "casing_acceleration": True, "plots": False},
    )
    del spec["integration"]["sampled_revs"]
    ds = rotorsweep.sweep(spec, out=tmp_path / "r", backend="cpu", progress=False)
    assert list(ds.bin_amp_1x_um.dims) == ["ramp_rate", "kt", "kr", "speed_bin"]
    assert ds.sizes["speed_bin"] == 15
    np.testing.assert_allclose(ds.speed_bin.values, np.arange(1010.0, 1300.0, 20.0))
    table = rows(tmp_path / "r" / "runup.csv")
    for k, r in enumerate(table):
        g, b = divmod(k, 15)
        v = ds.bin_amp_1x_um.isel(ramp_rate=g, kt=0, kr=0, speed_bin=b)
        assert (np.isnan(float(v)) and r["amp_1x_um"] in ("", "NaN", "nan")) or float(v) == float(r["amp_1x_um"])
    # The casing acceleration beside the series, in m/s², as casing.npy holds it.
    casing = np.load(tmp_path / "r" / "casing.npy")
    assert ds.casing_ax_m_s2.dims == ("ramp_rate", "kt", "kr", "t")
    assert ds.casing_ax_m_s2.attrs["units"] == "m/s^2"
    np.testing.assert_array_equal(ds.casing_ay_m_s2.values[1, 0, 0], casing[1, :, 1])
    inst = rows(tmp_path / "r" / "instances.csv")
    assert float(ds.peak_speed_rad_s.isel(ramp_rate=1, kt=0, kr=0)) == float(inst[1]["peak_speed_rad_s"])


def test_a_simulate_directory_opens(tmp_path):
    out = tmp_path / "sim"
    run("simulate", "--speed", "1200", "--kt", "2.5e7", "--kr", "0", "--t-end", "0.1", "--out", str(out))
    ds = rotorsweep.open(out)
    series = rows(out / "series.csv")
    assert ds.sizes["t"] == len(series)
    assert float(ds.series_x_um.isel(t=10)) == float(series[10]["x_um"])
    assert ds.attrs["speed_rad_s"] == 1200.0
    assert ds.sizes["rev"] == len(rows(out / "poincare.csv"))
    ramp = tmp_path / "ramp"
    run("simulate", "--ramp-from", "1000", "--ramp-to", "1200", "--ramp-rate", "2000", "--kt", "2.5e7",
        "--method", "rk4", "--out", str(ramp))
    dr = rotorsweep.open(ramp)
    assert dr.sizes["speed_bin"] == len(rows(ramp / "runup.csv"))


def test_a_sharded_directory_opens_only_after_merge(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(rotorsweep.to_toml(dict(BASE, axes={"speed": [800.0, 1000.0, 1200.0, 1400.0]},
                                            outputs={"plots": False})))
    out = tmp_path / "sharded"
    run("sweep", str(spec), "--out", str(out), "--backend", "cpu", "--shard", "0/2")
    with pytest.raises(rotorsweep.RotorsweepError, match="shards 1 of 2 missing"):
        rotorsweep.open(out)
    run("sweep", str(spec), "--out", str(out), "--backend", "cpu", "--shard", "1/2")
    if not (out / "manifest.json").exists():
        run("merge", str(out))
    ds = rotorsweep.open(out)
    assert ds.sizes["speed"] == 4


def test_an_edited_file_is_refused(speed_sweep, tmp_path):
    out, _ = speed_sweep
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    text = (copy / "instances.csv").read_text().replace(",ok,", ",diverged,", 1)
    (copy / "instances.csv").write_text(text)
    with pytest.raises(rotorsweep.RotorsweepError, match="instances.csv differs from the checksum"):
        rotorsweep.open(copy)


def test_a_bad_spec_key_raises_naming_it(tmp_path):
    spec = dict(BASE, axes={"speed": [1000.0], "ktt": [2.5e7]}, outputs={"plots": False})
    with pytest.raises(rotorsweep.RotorsweepError, match="ktt"):
        rotorsweep.sweep(spec, out=tmp_path / "bad", backend="cpu", progress=False)
    spec = dict(BASE, axes={"speed": [1000.0]}, integration={"steps_per_rev": 128, "transient_revs": 10, "sampld_revs": 5})
    with pytest.raises(rotorsweep.RotorsweepError, match="sampld_revs"):
        rotorsweep.sweep(spec, out=tmp_path / "bad2", backend="cpu", progress=False)
    assert not (tmp_path / "bad").exists() or not (tmp_path / "bad" / "manifest.json").exists()


def test_the_dataset_saves_to_netcdf_and_reads_back(speed_sweep, tmp_path):
    xr = pytest.importorskip("xarray")
    _, ds = speed_sweep
    path = tmp_path / "sweep.nc"
    ds.to_netcdf(path)
    back = xr.open_dataset(path)
    np.testing.assert_array_equal(back.p2p_x_um.values, ds.p2p_x_um.values)
    assert list(back.status.values.ravel()) == list(ds.status.values.ravel())


def test_a_sweep_shows_its_progress(tmp_path, capfd):
    spec = dict(BASE, axes={"speed": {"start": 800.0, "stop": 1400.0, "num": 8}}, outputs={"plots": False})
    rotorsweep.sweep(spec, out=tmp_path / "p", backend="cpu", progress="lines", extra_args=["--batch-size", "2"])
    err = capfd.readouterr().err
    assert "rotorsweep sweep: 8 instances" in err
    assert "% of the instance-steps" in err
    assert "done in" in err


def test_a_refined_map_opens_as_the_regular_fine_grid(tmp_path):
    spec = dict(
        BASE,
        axes={"speed": {"start": 1000.0, "stop": 2000.0, "num": 9}, "kr": {"start": 5e6, "stop": 1.25e8, "num": 9, "scale": "log"}, "kt": [2.5e7]},
        refine={"axes": ["speed", "kr"], "levels": 2, "on": "class"},
        outputs={"lyapunov": True, "plots": False},
    )
    spec["preset"] = "paper_literal_friction"
    ds = rotorsweep.sweep(spec, out=tmp_path / "r", backend="cpu", progress=False)
    assert dict(ds.sizes)["speed"] == 9 and dict(ds.sizes)["kr"] == 9
    table = rows(tmp_path / "r" / "instances.csv")
    for r in table:
        i, j = divmod(int(r["index"]), 9)
        cell = ds.isel(speed=i, kr=j, kt=0)
        assert str(cell.refined.values) == r["refined"]
        assert str(cell["class"].values) == r["class"]
        if r["refined"] == "filled":
            assert int(cell.filled_from) == int(r["filled_from"])
        else:
            assert np.isnan(float(cell.filled_from))
    # The coarse grid (every 4th value and the last) is always computed.
    assert all(r["refined"] == "computed" for r in table if int(r["index"]) in (0, 4, 8, 36, 40, 44, 72, 76, 80))


def _resealed(manifest_path, edit):
    """The manifest edited by `edit`, then sealed again as rotorsweep seals it, so that the
    check behind the seal (a shape, a missing checksum) is the one that must fire."""
    import hashlib
    import json

    from rotorsweep._open import _compact_json

    m = json.loads(manifest_path.read_text())
    edit(m)
    m.pop("integrity", None)
    m["integrity"] = hashlib.sha256(_compact_json(m).encode()).hexdigest()
    manifest_path.write_text(json.dumps(m, indent=2, ensure_ascii=False))


def test_the_manifest_is_checked_against_its_own_checksum_and_shapes(speed_sweep, tmp_path):
    out, _ = speed_sweep
    # Re-sealing an untouched manifest gives the checksum rotorsweep wrote (the same
    # serialisation, numbers included): it opens.
    same = tmp_path / "same"
    shutil.copytree(out, same)
    sealed = __import__("json").loads((same / "manifest.json").read_text())["integrity"]
    _resealed(same / "manifest.json", lambda m: None)
    assert __import__("json").loads((same / "manifest.json").read_text())["integrity"] == sealed
    rotorsweep.open(same)
    # An edited axis value: the coordinates would lie; refused as `plot` refuses it.
    edited = tmp_path / "edited"
    shutil.copytree(out, edited)
    text = (edited / "manifest.json").read_text().replace("600.0", "650.0", 1)
    (edited / "manifest.json").write_text(text)
    with pytest.raises(rotorsweep.RotorsweepError, match="was edited after it was written"):
        rotorsweep.open(edited)
    message = subprocess.run([rotorsweep.find_binary(), "plot", str(edited)], capture_output=True, text=True)
    assert message.returncode != 0 and "manifest.json" in message.stderr
    # No checksum at all (a 0.1 manifest): refused, as plot refuses it.
    old = tmp_path / "old"
    shutil.copytree(out, old)
    m = __import__("json").loads((old / "manifest.json").read_text())
    del m["integrity"]
    (old / "manifest.json").write_text(__import__("json").dumps(m))
    with pytest.raises(rotorsweep.RotorsweepError, match="carries no checksum"):
        rotorsweep.open(old)
    # A wrong series shape behind a valid seal: the shape check fires.
    shape = tmp_path / "shape"
    shutil.copytree(out, shape)
    _resealed(shape / "manifest.json", lambda m: m["files"]["series"]["shape"].__setitem__(1, 999))
    with pytest.raises(rotorsweep.RotorsweepError, match=r"series.npy: shape .* is not the \[20, 999, 2\]"):
        rotorsweep.open(shape)


def test_every_bad_directory_raises_the_packages_own_error(speed_sweep, tmp_path):
    out, _ = speed_sweep
    cases = {}
    # A foreign manifest, an incomplete one, a JSON that is not an object.
    for name, text in {"foreign": '{"hello": 1}', "list": "[1, 2]", "binary": "\udcff"}.items():
        d = tmp_path / name
        d.mkdir()
        (d / "manifest.json").write_bytes(text.encode("utf-8", "surrogateescape"))
        cases[name] = d
    incomplete = tmp_path / "incomplete"
    shutil.copytree(out, incomplete)
    _resealed(incomplete / "manifest.json", lambda m: m.pop("grid_shape"))
    cases["incomplete"] = incomplete
    # A truncated array whose checksum the manifest does not carry.
    truncated = tmp_path / "truncated"
    shutil.copytree(out, truncated)
    _resealed(truncated / "manifest.json", lambda m: m["files"]["poincare"].pop("sha256"))
    data = (truncated / "poincare.npy").read_bytes()
    (truncated / "poincare.npy").write_bytes(data[: len(data) // 2])
    cases["truncated"] = truncated
    unreadable = tmp_path / "unreadable"
    shutil.copytree(out, unreadable)
    (unreadable / "manifest.json").unlink()
    (unreadable / "manifest.json").mkdir()  # unreadable as a file, even to root
    cases["unreadable"] = unreadable
    cases["missing"] = tmp_path / "no-such-dir"
    summary = tmp_path / "bad-simulate"
    summary.mkdir()
    (summary / "summary.json").write_text('{"speed_rad_s": 1000}')
    cases["bad-simulate"] = summary
    for name, d in cases.items():
        with pytest.raises(rotorsweep.RotorsweepError):
            rotorsweep.open(d)
    # sweep(): a bad binary and a bad spec are the package's errors too.
    for binary in [str(tmp_path / "nothing"), str(tmp_path), 42]:
        with pytest.raises(rotorsweep.RotorsweepError, match="binary="):
            rotorsweep.sweep({"axes": {"speed": [1000.0]}}, out=tmp_path / "x", binary=binary)
    with pytest.raises(rotorsweep.RotorsweepError, match="a path to a spec TOML file or a dict"):
        rotorsweep.sweep(42, out=tmp_path / "x")


def test_a_down_only_continuation_is_labelled_down(tmp_path):
    spec = dict(
        BASE,
        preset="fig6e",
        axes={"speed": {"start": 1200.0, "stop": 1400.0, "num": 3}},
        continuation={"axis": "speed", "direction": "down"},
        outputs={"plots": False},
    )
    spec["integration"] = {"steps_per_rev": 128, "transient_revs": 10, "sampled_revs": 10}
    ds = rotorsweep.sweep(spec, out=tmp_path / "down", backend="cpu", progress=False)
    assert list(ds.branch.values) == ["down"]
    table = rows(tmp_path / "down" / "instances.csv")
    assert {r["branch"] for r in table} == {"down"}
    for r in table:
        cell = ds.sel(speed=float(r["speed_rad_s"]), branch="down")
        assert float(cell.p2p_x_um) == float(r["p2p_x_um"])


def test_sweep_leaves_no_temporary_folder_when_given_out(tmp_path):
    import tempfile

    before = {p.name for p in Path(tempfile.gettempdir()).glob("rotorsweep-*")}
    spec = dict(BASE, axes={"speed": [1000.0]}, outputs={"plots": False})
    spec["integration"] = {"steps_per_rev": 64, "transient_revs": 2, "sampled_revs": 2}
    rotorsweep.sweep(spec, out=tmp_path / "a", backend="cpu", progress=False)
    with pytest.raises(rotorsweep.RotorsweepError):
        rotorsweep.sweep(dict(spec, colour="red"), out=tmp_path / "b", backend="cpu", progress=False)
    after = {p.name for p in Path(tempfile.gettempdir()).glob("rotorsweep-*")}
    assert after == before


def test_an_interrupted_run_is_sent_to_resume(tmp_path):
    import os

    spec = tmp_path / "spec.toml"
    spec.write_text(rotorsweep.to_toml(dict(BASE, axes={"speed": [800.0, 1000.0, 1200.0, 1400.0]},
                                            outputs={"plots": False})))
    out = tmp_path / "killed"
    killed = subprocess.run(
        [rotorsweep.find_binary(), "sweep", str(spec), "--out", str(out), "--backend", "cpu", "--batch-size", "1"],
        capture_output=True, text=True, env=dict(os.environ, ROTORSWEEP_FAULT="kill@8"),
    )
    assert killed.returncode != 0
    with pytest.raises(rotorsweep.RotorsweepError, match="--resume"):
        rotorsweep.open(out)
    run("sweep", str(spec), "--out", str(out), "--backend", "cpu", "--resume")
    assert rotorsweep.open(out).sizes["speed"] == 4


LAZY_AFTER_CHANGE = r"""
import sys, rotorsweep
ds = rotorsweep.open_dataset(sys.argv[1])
first = float(ds.poincare_x_um.isel(speed=0, kt=0, kr=0, rev=0))
path = sys.argv[1] + "/poincare.npy"
if sys.argv[2] == "truncate":
    with open(path, "r+b") as f:
        f.truncate(200)
else:
    data = bytearray(open(path, "rb").read())
    data[-8:] = bytes(8)
    open(path, "r+b").write(bytes(data))
try:
    float(ds.poincare_x_um.isel(speed=4, kt=1, kr=1, rev=19))
    print("read")
except rotorsweep.RotorsweepError as e:
    print("refused:", e)
"""


def test_a_lazy_array_changed_after_its_first_read_is_refused_not_a_crash(speed_sweep, tmp_path):
    import subprocess, sys
    out, _ = speed_sweep
    for change in ("truncate", "overwrite"):
        d = tmp_path / change
        shutil.copytree(out, d)
        run = subprocess.run([sys.executable, "-c", LAZY_AFTER_CHANGE, str(d), change],
                             capture_output=True, text=True)
        # A SIGBUS would end it with -7 and print nothing.
        assert run.returncode == 0, (change, run.returncode, run.stderr)
        assert run.stdout.startswith("refused:"), (change, run.stdout)
        assert "poincare.npy" in run.stdout


def test_specs_from_python_are_written_as_toml_numbers_and_any_unicode(tmp_path):
    spec = {
        "preset": "paper_printed",
        "axes": {"speed": list(np.linspace(900.0, 1300.0, 2)), "kt": np.array([2.5e7]), "kr": [np.float64(0.0)]},
        "integration": {"steps_per_rev": np.int64(128), "transient_revs": 5, "sampled_revs": 5},
        "outputs": {"plots": False},
    }
    text = rotorsweep.to_toml(spec)
    assert "np.float64" not in text and "900.0" in text, text
    import tomllib
    # The TOML reads back as the spec, key order and all (the axes' order is the grid's).
    back = tomllib.loads(rotorsweep.to_toml({"axes": {"kr": [1.0], "speed": {"start": 1.0, "stop": 2.0, "num": 2}}, "名前": "🦀 \"q\""}))
    assert list(back["axes"]) == ["kr", "speed"] and back["名前"] == "🦀 \"q\"", back
    ds = rotorsweep.sweep(spec, out=tmp_path / "np", backend="cpu", progress=False)
    assert ds.speed.values.tolist() == [900.0, 1300.0]
    # A key the engine does not know, in any script: its own message names it, and no
    # deleted temporary file.
    for key in ("spëed", "速度", "🦀"):
        bad = dict(spec, axes={key: [1000.0]})
        with pytest.raises(rotorsweep.RotorsweepError) as e:
            rotorsweep.sweep(bad, out=tmp_path / "bad", backend="cpu", progress=False)
        assert key in str(e.value), str(e.value)
        assert "spec.json" not in str(e.value) and "rotorsweep-" not in str(e.value), str(e.value)
    with pytest.raises(rotorsweep.RotorsweepError, match="spec key axes.speed"):
        rotorsweep.to_toml({"axes": {"speed": [object()]}})


INTERRUPTED = r"""
import sys, rotorsweep
spec = {"axes": {"speed": {"start": 600.0, "stop": 1400.0, "num": 256}, "kt": [2.5e7], "kr": [0.0, 2.5e7]},
        "integration": {"transient_revs": 300, "sampled_revs": 150},
        "outputs": {"plots": False}}
print("started", flush=True)
rotorsweep.sweep(spec, out=sys.argv[1], backend="cpu", progress=False, extra_args=["--batch-size", "16"])
"""


def test_an_interrupt_stops_the_command_and_leaves_the_directory_resumable(tmp_path):
    import signal, subprocess, sys, time
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", INTERRUPTED, str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "started"
    # Until some batches are stored, then SIGINT to the Python process alone.
    deadline = time.time() + 60
    while time.time() < deadline and not any(out.glob(".partial/*/part-*.bin")):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    sent = time.time()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "KeyboardInterrupt" in err, err
    # The command stopped with it, at once (the whole run takes several seconds): not
    # finished, not in use, and the run resumes from what it kept.
    assert time.time() - sent < 3, time.time() - sent
    assert not (out / "manifest.json").exists(), "the command ran on to the end"
    ds = rotorsweep.sweep(
        {"axes": {"speed": {"start": 600.0, "stop": 1400.0, "num": 256}, "kt": [2.5e7], "kr": [0.0, 2.5e7]},
         "integration": {"transient_revs": 300, "sampled_revs": 150}, "outputs": {"plots": False}},
        out=out, backend="cpu", progress=False, resume=True,
    )
    assert ds.sizes["speed"] == 256
