"""The Python module against the command line: same bytes, clear errors, cancellation."""
import os
import subprocess
import time

import numpy as np
import pytest

import mimesh

CLI = os.environ.get("MIMESH_CLI", "mimesh")
SAMPLE = os.environ["MIMESH_SAMPLE"]


def cube():
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float64)
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int64)
    return v, f


def edges_closed(faces):
    """Every undirected edge in exactly two faces, and every directed edge once (oriented)."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    _, counts = np.unique(directed, axis=0, return_counts=True)
    undirected = np.sort(directed, axis=1)
    _, ucounts = np.unique(undirected, axis=0, return_counts=True)
    return counts.max() == 1 and (ucounts == 2).all()


def test_version_is_the_cli_version():
    out = subprocess.run([CLI, "--version"], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["mimesh", mimesh.__version__]


def test_in_memory_round_trip_matches_cli_bytes(tmp_path):
    cli_out = tmp_path / "cli.ply"
    subprocess.run([CLI, "resample", SAMPLE, "-o", str(cli_out), "--cells", "20000", "-q"], check=True)
    v, f = mimesh.read_mesh(SAMPLE)
    rv, rf = mimesh.resample(v, f, cells=20000)
    assert rv.dtype == np.float64 and rf.dtype == np.uint32 and rv.shape[1] == 3 and rf.shape[1] == 3
    assert edges_closed(rf)
    py_out = tmp_path / "py.ply"
    mimesh.write_mesh(str(py_out), rv, rf)
    assert py_out.read_bytes() == cli_out.read_bytes()
    # float32 vertices and int32 faces give the same result as the file run (float sample).
    rv32, rf32 = mimesh.resample(v.astype(np.float32), f.astype(np.int32), cells=20000)
    assert np.array_equal(rv32, rv) and np.array_equal(rf32, rf)


def test_resample_file_matches_cli_bytes_under_a_budget(tmp_path):
    cli_out, py_out = tmp_path / "cli.ply", tmp_path / "py.ply"
    subprocess.run([CLI, "resample", SAMPLE, "-o", str(cli_out), "--resolution", "96", "-q"], check=True)
    stages = []
    report = mimesh.resample_file(SAMPLE, str(py_out), resolution=96, max_ram="256M",
                                  tmp_dir=str(tmp_path), progress=lambda s, x: stages.append(s))
    assert py_out.read_bytes() == cli_out.read_bytes()
    assert report["output_triangles"] > 0 and report["cells"][0] > 0
    assert stages and stages[-1] == "done"


def test_lods_level_zero_is_the_plain_run():
    v, f = mimesh.read_mesh(SAMPLE)
    levels = mimesh.resample_lods(v, f, 3, resolution=64)
    assert len(levels) == 3
    rv, rf = mimesh.resample(v, f, resolution=64)
    assert np.array_equal(levels[0][0], rv) and np.array_equal(levels[0][1], rf)
    counts = [lf.shape[0] for _, lf in levels]
    assert counts[0] > counts[1] > counts[2] > 0
    assert all(edges_closed(lf) for _, lf in levels)


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((8, 2)), cube()[1], "vertices must have shape"),
    (cube()[0], cube()[1][:, :2], "faces must have shape"),
    (cube()[0], cube()[1].astype(np.float64), "faces must be integers"),
    (cube()[0], cube()[1] + 8, "outside [0, 8)"),
    (cube()[0], -cube()[1], "outside [0, 8)"),
    (np.array([["a", "b", "c"]]), np.array([[0, 0, 0]]), "vertices must be numbers"),
])
def test_bad_arrays_raise_value_error(vertices, faces, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace(")", r"\)")):
        mimesh.resample(vertices, faces, cells=1000)


def test_bad_options_raise_value_error():
    v, f = cube()
    with pytest.raises(ValueError, match="only one of"):
        mimesh.resample(v, f, cells=1000, resolution=10)
    with pytest.raises(ValueError, match="inside"):
        mimesh.resample(v, f, inside="odd")
    with pytest.raises(ValueError):
        mimesh.resample(v, f, cells=-5)


def test_file_errors_carry_the_message(tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n")
    with pytest.raises(mimesh.Error, match="bad.ply"):
        mimesh.resample_file(str(bad), str(tmp_path / "out.ply"))
    assert not (tmp_path / "out.ply").exists()
    with pytest.raises(OSError, match="missing.ply"):
        mimesh.resample_file(str(tmp_path / "missing.ply"), str(tmp_path / "out.ply"))


def test_a_cancelled_run_raises_and_leaves_no_output(tmp_path):
    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop(stage)

    out = tmp_path / "out.ply"
    with pytest.raises(Stop):
        mimesh.resample_file(SAMPLE, str(out), cells=2e6, tmp_dir=str(tmp_path), progress=stop)
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    v, f = mimesh.read_mesh(SAMPLE)
    with pytest.raises(Stop):
        mimesh.resample(v, f, cells=2e6, progress=stop)


def test_a_run_cancelled_while_it_goes_stops_early(tmp_path):
    """Cancelling at the second progress report stops the stages: the run uses a fraction of
    the CPU of the same run left to finish (CPU of all threads, so the machine's load does not
    decide it)."""
    calls = []

    def stop_later(stage, fraction):
        calls.append(stage)
        if len(calls) == 2:
            raise KeyboardInterrupt

    out = tmp_path / "out.ply"
    start = time.process_time()
    with pytest.raises(KeyboardInterrupt):
        mimesh.resample_file(SAMPLE, str(out), cells=2e7, tmp_dir=str(tmp_path), progress=stop_later)
    cancelled = time.process_time() - start
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
    start = time.process_time()
    mimesh.resample_file(SAMPLE, str(out), cells=2e7, tmp_dir=str(tmp_path))
    full = time.process_time() - start
    assert cancelled < 0.5 * full, (cancelled, full)


def test_output_arrays_own_their_memory():
    v, f = cube()
    rv, rf = mimesh.resample(v, f, resolution=8)
    assert rv.base is not None and rf.base is not None  # views of the result's buffers, not copies
    assert rv.flags.c_contiguous and rf.flags.c_contiguous
    del v, f
    assert np.isfinite(rv).all() and rf.max() < rv.shape[0]
