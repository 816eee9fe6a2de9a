"""The Python module against the C++ library and CLI: same bytes, same errors."""
import math
import os
import re
import pathlib
import subprocess
import sys
import threading

import numpy as np
import pytest

import dsc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_descriptors(cli, input_path, out, *extra):
    subprocess.run([cli, "describe", "--input", str(input_path), "--out", str(out), *extra], check=True,
                   capture_output=True)
    method, frames, values = dsc.read_descriptor_file(out)
    return method, frames, values


@pytest.fixture(scope="module")
def net():
    return dsc.DSC()


def test_describe_equals_cli_bit_for_bit_on_simulated_scans(cli, sim_sequence, net, tmp_path):
    method, frames, values = cli_descriptors(cli, sim_sequence, tmp_path / "cli.dscd")
    assert method == "dsc" and frames == list(range(12)) and values.shape == (12, 1, 256)
    seq = dsc.KittiSequence(sim_sequence)
    assert len(seq) == 12
    for i in range(len(seq)):
        d = net.describe(seq[i])
        assert d.dtype == np.float32 and d.shape == (256,)
        assert np.array_equal(d, values[i, 0]), i
    assert abs(float(np.linalg.norm(values[0, 0])) - 1.0) < 1e-5


def test_describe_equals_cli_bit_for_bit_on_real_scans(cli, real_sequence, net, tmp_path):
    _, frames, values = cli_descriptors(cli, real_sequence, tmp_path / "real.dscd", "--allow-sparse")
    seq = dsc.KittiSequence(real_sequence, allow_sparse=True)
    assert [seq.frame_index(i) for i in range(len(seq))] == frames
    for i in range(len(seq)):
        assert np.array_equal(net.describe(dsc.read_kitti_bin(real_sequence / "velodyne" / f"{frames[i]:06d}.bin")),
                              values[i, 0]), frames[i]


def test_every_input_layout_gives_the_same_descriptor(sim_sequence, net):
    pts = dsc.read_kitti_bin(sim_sequence / "velodyne" / "000003.bin")
    assert pts.dtype == np.float32 and pts.shape[1] == 4 and pts.flags.c_contiguous
    ref = net.describe(pts)
    assert np.array_equal(net.describe(pts.astype(np.float64)), ref)
    assert np.array_equal(net.describe(np.asfortranarray(pts)), ref)
    wide = np.zeros((pts.shape[0], 8), np.float32)
    wide[:, ::2] = pts
    assert np.array_equal(net.describe(wide[:, ::2]), ref)  # strided view
    # A C-contiguous float32 (N, 4) array is read in place, an offset view of a larger one too.
    tail = pts[5:]
    assert tail.flags.c_contiguous and not tail.flags.owndata
    assert np.array_equal(net.describe(tail), net.describe(tail.astype(np.float64)))
    before = pts.copy()
    net.describe(pts)
    assert np.array_equal(pts, before)  # not written
    # (N, 3): intensity 0, which DSC does not read.
    assert np.array_equal(net.describe(pts[:, :3].copy()), ref)
    assert np.array_equal(net.describe(pts[:, :3].astype(np.float64)), ref)


def test_batch_equals_one_by_one(sim_sequence, net):
    seq = dsc.KittiSequence(sim_sequence)
    scans = [seq[i] for i in range(6)]
    batch = net.describe_batch(scans, threads=2)
    assert batch.shape == (6, 256) and batch.dtype == np.float32
    for i, s in enumerate(scans):
        assert np.array_equal(batch[i], net.describe(s))


def test_describe_releases_the_gil(sim_sequence, net):
    pts = dsc.read_kitti_bin(sim_sequence / "velodyne" / "000000.bin")
    results = [None] * 4
    def work(k):
        results[k] = net.describe(pts)
    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert np.array_equal(r, results[0])


def test_yaw_hypotheses(sim_sequence):
    pts = dsc.read_kitti_bin(sim_sequence / "velodyne" / "000000.bin")
    d = dsc.DSC(yaw_hypotheses=4).describe(pts)
    assert d.shape == (4, 256)
    assert np.array_equal(d[0], dsc.DSC().describe(pts))


def test_bad_input_raises_with_the_library_message(net, tmp_path):
    with pytest.raises(dsc.Error, match=r"\(N, 3\) or \(N, 4\)"):
        net.describe(np.zeros((10, 5), np.float32))
    with pytest.raises(dsc.Error, match="float32 or float64"):
        net.describe(np.zeros((10, 3), np.int32))
    with pytest.raises(dsc.Error, match="expected an"):
        net.describe(np.zeros(12, np.float32))
    assert issubclass(dsc.Error, ValueError)
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a model")
    with pytest.raises(dsc.Error, match=re.escape(str(bad)) + ": not a dsc model file"):
        dsc.DSC(model=str(bad))
    missing = tmp_path / "missing.pt"
    with pytest.raises(dsc.Error, match="DSC model not found"):
        dsc.DSC(model=missing)
    with pytest.raises(dsc.Error, match="missing.bin"):
        dsc.read_kitti_bin(tmp_path / "missing.bin")
    with pytest.raises(dsc.Error):
        dsc.baseline("nope")


def test_baselines(sim_sequence):
    seq = dsc.KittiSequence(sim_sequence)
    a, far = seq[0], seq[11]
    for name in ["sc", "isc", "m2dp", "iris"]:
        m = dsc.baseline(name)
        assert m.name == name
        da, db = m.describe(a), m.describe(far)
        assert np.array_equal(da.values, m.describe(a).values)
        assert da.key.dtype == np.float32 and da.key.size > 0
        assert m.similarity(da, da) >= m.similarity(da, db)
    assert dsc.ScanContext().describe(a).values.shape == (20, 60)  # rings x sectors


def test_semantic_scan_context_reads_the_labels(sim_sequence):
    seq = dsc.KittiSequence(sim_sequence)
    a, far = seq[0], seq[11]
    la = seq.labels(0)
    assert la is not None and la.dtype == np.uint16 and la.shape == (a.shape[0],)
    raw = dsc.read_labels(sim_sequence / "labels" / "000000.label")
    assert raw.dtype == np.uint32 and np.array_equal((raw & 0xFFFF).astype(np.uint16), la)
    assert np.array_equal(dsc.open(str(sim_sequence)).labels(0), la)
    ssc = dsc.SemanticScanContext()
    assert ssc.name == "ssc"
    da, db = ssc.describe(a, la), ssc.describe(far, seq.labels(11))
    assert np.array_equal(da.values, ssc.describe(a, raw).values)  # instance bits ignored
    assert ssc.similarity(da, da) > ssc.similarity(da, db)
    with pytest.raises(dsc.Error, match="label"):
        ssc.describe(a)  # SSC needs one label per point
    with pytest.raises(dsc.Error, match=f"3 labels for {a.shape[0]} points"):
        ssc.describe(a, la[:3])
    # The other methods ignore labels.
    sc = dsc.ScanContext()
    assert np.array_equal(sc.describe(a, la).values, sc.describe(a).values)


def test_database_search_exclusion_and_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    keys = rng.standard_normal((50, 16)).astype(np.float32)
    db = dsc.Database(16)
    for i, k in enumerate(keys):
        assert db.add(k, frame=100 + i, time=float(i)) == i
    assert len(db) == 50 and db.dim == 16
    top = db.search(keys[7], k=3)
    assert top[0] == (107, 0.0) and len(top) == 3
    assert top[1][1] == pytest.approx(float(np.sort(np.linalg.norm(keys - keys[7], axis=1))[1]), rel=1e-6)
    # Only entries with time <= 20 - 5: frame 107 is old enough, 130 is not.
    assert db.search(keys[7], k=1, t_query=20.0, exclude_seconds=5.0)[0][0] == 107
    assert db.search(keys[30], k=1, t_query=20.0, exclude_seconds=5.0)[0][0] != 130
    db.save(tmp_path / "map.dscdb")
    back = dsc.Database.load(tmp_path / "map.dscdb")
    assert len(back) == 50
    for k in keys[::7]:
        assert back.search(k, k=5) == db.search(k, k=5)
    with pytest.raises(dsc.Error):
        db.search(np.zeros(3, np.float32))


def cli_loops(cli, sequence, out, *extra):
    subprocess.run([cli, "loop", "--input", str(sequence), "--method", "dsc", "--exclude-seconds", "0",
                    "--out", str(out), *extra], check=True, capture_output=True)
    return [line.split(",") for line in out.read_text().splitlines()[1:]]


def test_loop_closure_equals_cli(cli, sim_sequence, net, tmp_path):
    expected = cli_loops(cli, sim_sequence, tmp_path / "loops.csv", "--threshold", "2", "--no-verify")
    seq = dsc.KittiSequence(sim_sequence)
    lc = dsc.LoopClosure(net, exclude_seconds=0.0, threshold=2.0)
    got = []
    for i in range(len(seq)):
        m = lc.process(seq[i], frame=i, time=seq.times[i], camera_pose=seq.camera_poses[i])
        if m and m["reported"]:
            # the CLI's columns: query, match, L2 distance, relative yaw in degrees where estimated
            yaw = "" if m["yaw"] is None else f"{m['yaw'] * (180.0 / math.pi):.6g}"
            got.append([str(m["query"]), str(m["match"]), f"{m['distance']:.6g}", yaw])
    assert got == expected and len(got) == 11
    s = lc.summary()
    assert s["frames"] == 12 and s["reported"] == 11


def test_verified_loop_closure_reports_the_cli_pairs(cli, sim_sequence, net, tmp_path):
    if not dsc.registration_available():
        pytest.skip("this build has no Open3D")
    expected = cli_loops(cli, sim_sequence, tmp_path / "verified.csv", "--threshold", "2")
    seq = dsc.KittiSequence(sim_sequence)
    lc = dsc.LoopClosure(net, exclude_seconds=0.0, threshold=2.0, verify=True)
    got = []
    for i in range(len(seq)):
        m = lc.process(seq[i], frame=i, time=seq.times[i], camera_pose=seq.camera_poses[i])
        if m and m["reported"]:
            assert m["accepted"] and m["pose"].shape == (4, 4) and m["fitness"] >= 0.6 and m["rmse"] <= 0.45
            # consecutive frames 0.1 s apart while the car waits: the scans are registered almost in place
            assert np.linalg.norm(m["pose"][:3, 3]) < 2.75
            got.append([str(m["query"]), str(m["match"])])
    assert got == [row[:2] for row in expected] and len(got) >= 5


def test_verified_loop_closure_has_no_gate_by_default(cli, sim_sequence, net, tmp_path):
    if not dsc.registration_available():
        pytest.skip("this build has no Open3D")
    # dsc loop and LoopClosure(verify=True) verify the best candidates of every frame by default,
    # whatever their descriptor distance: the same loops as with no bound at all
    expected = cli_loops(cli, sim_sequence, tmp_path / "default.csv")
    ungated = cli_loops(cli, sim_sequence, tmp_path / "ungated.csv", "--threshold", "inf")
    assert expected == ungated
    seq = dsc.KittiSequence(sim_sequence)
    lc = dsc.LoopClosure(net, exclude_seconds=0.0, verify=True, lidar_to_pose=seq.Tr)
    assert lc.threshold == math.inf
    assert dsc.LoopClosure(net).threshold == math.inf
    assert dsc.LoopClosure(net, verify=True, threshold=0.5).threshold == 0.5
    got = []
    for i in range(len(seq)):
        m = lc.process(seq[i], frame=i, time=seq.times[i], camera_pose=seq.camera_poses[i])
        if m and m["reported"]:
            info = m["information"]
            assert info.shape == (6, 6) and np.allclose(info, info.T) and np.all(np.linalg.eigvalsh(info) > 0)
            assert 0.0 < m["search_score"] <= 1.0
            got.append([str(m["query"]), str(m["match"])])
    assert got == [row[:2] for row in expected] and len(got) >= 5
    s = lc.summary()
    assert s["wrong"] == 0 and s["correct"] == len(got)


def test_loop_closure_run_equals_cli(cli, sim_sequence, net, tmp_path):
    if not dsc.registration_available():
        pytest.skip("this build has no Open3D")
    # run() streams the folder as dsc loop --input does (worker threads, the recording's poses as
    # ground truth and odometry): the same loops with the same poses, as the CLI prints them
    expected = cli_loops(cli, sim_sequence, tmp_path / "loops.csv")
    seq = dsc.KittiSequence(sim_sequence)
    lc = dsc.LoopClosure(net, exclude_seconds=0.0, verify=True, lidar_to_pose=seq.Tr, threads=2)
    reported = []
    frames = lc.run(seq, progress=lambda done, total: reported.append((done, total)))
    assert reported == [(8, 12), (12, 12)]  # every 4 frames a thread, and the end
    assert [m["query"] for m in frames] == list(range(1, len(seq)))  # every frame after the first has a candidate
    got = [m for m in frames if m["reported"]]
    assert [[str(m["query"]), str(m["match"])] for m in got] == [row[:2] for row in expected] and len(got) >= 5
    for m, row in zip(got, expected):
        assert [f"{v:.9g}" for v in m["pose"][:3, 3]] == row[4:7]
    s = lc.summary()
    assert s["frames"] == len(seq) and s["wrong"] == 0 and s["correct"] == len(got)
    with pytest.raises(dsc.Error):
        dsc.LoopClosure(net, threads=0)


def test_loop_closure_from_threads_takes_turns(sim_sequence, net):
    # process() releases the GIL: frames given from four threads at once are processed one at a
    # time (the same number of frames in the map, no crash)
    import threading
    seq = dsc.KittiSequence(sim_sequence)
    lc = dsc.LoopClosure(net, exclude_seconds=0.0)
    scans = [seq[i] for i in range(len(seq))]
    def work(k):
        for i in range(k, len(scans), 4):
            lc.process(scans[i], frame=i, time=float(i))
    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert lc.summary()["frames"] == 0  # no poses given
    m = lc.process(scans[0], frame=len(scans), time=1e6)
    assert m is not None


def test_metrics_on_hand_made_scores():
    scores, labels = [0.9, 0.8, 0.7, 0.6], [1, 0, 1, 0]
    m = dsc.pair_metrics(scores, labels)
    assert m["f1_max"] == pytest.approx(0.8) and m["f1_threshold"] == 0.7
    assert m["p_r0"] == 1.0 and m["r_p100"] == 0.5 and m["ep"] == 0.75
    assert (m["positives"], m["negatives"]) == (2, 2)
    p, r, t = dsc.pr_curve(scores, labels)
    # scikit-learn's layout: thresholds ascend, precision / recall end with the sentinel (1, 0)
    assert list(t) == [0.6, 0.7, 0.8, 0.9]
    assert list(p) == pytest.approx([0.5, 2 / 3, 0.5, 1.0, 1.0]) and list(r) == [1.0, 1.0, 0.5, 0.5, 0.0]
    with pytest.raises(dsc.Error):
        dsc.pair_metrics([0.1], [1, 0])


def test_readers_and_resources(sim_sequence):
    poses = dsc.read_poses(sim_sequence / "poses.txt")
    assert len(poses) == 12 and poses[0].shape == (4, 4)
    assert len(dsc.read_times(sim_sequence / "times.txt")) == 12
    assert pathlib.Path(dsc.model_path()).exists()
    # dsc.open detects the KITTI layout and yields the same frames, times and poses as KittiSequence
    opened, kitti = dsc.open(sim_sequence), dsc.KittiSequence(sim_sequence)
    assert opened.kind == "kitti" and "kitti" in dsc.input_formats() and len(opened) == 12
    assert np.array_equal(opened[5], kitti[5]) and opened.times == kitti.times
    assert all(np.array_equal(a, b) for a, b in zip(opened.camera_poses, kitti.camera_poses))
    with pytest.raises(IndexError):
        opened[12]
    with pytest.raises(dsc.Error, match="nowhere"):
        dsc.open(sim_sequence / "nowhere")
    assert (pathlib.Path(dsc.data_dir()) / "kitti" / "sequences" / "00" / "poses.txt").exists()


def test_help_is_useful():
    text = dsc.__doc__
    for word in ["DSC", "Database", "LoopClosure", "pair_metrics", "dsc.Error"]:
        assert word in text
    assert "GIL" in dsc.DSC.describe.__doc__
    assert dsc.Database.search.__doc__


def test_example_script_runs(sim_sequence):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "loop_closure.py"), str(sim_sequence),
                        "--exclude-seconds", "0", "--threshold", "2"],
                       capture_output=True, text=True, env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "query_frame,match_frame,distance" and len(lines) == 12
    assert "12 frames" in r.stderr


def test_set_loop_threshold_writes_the_gate_and_keeps_the_weights(net, tmp_path):
    script = ROOT / "scripts" / "set_loop_threshold.py"
    shipped = pathlib.Path(dsc.model_path())
    run = lambda *a: subprocess.run([sys.executable, str(script), *map(str, a)], capture_output=True, text=True)
    # The shipped gate written again gives the shipped file byte for byte (header and checksum).
    same = tmp_path / "same.dscm"
    assert run(shipped, same, 0.71).returncode == 0
    assert same.read_bytes() == shipped.read_bytes()
    # Another gate: the same descriptors, the new gate.
    gated = tmp_path / "gated.dscm"
    assert run(shipped, gated, 0.5).returncode == 0
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, 4000)
    r = rng.uniform(3, 50, 4000)
    points = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-1.5, 3, 4000)], axis=1).astype(np.float32)
    other = dsc.DSC(model=str(gated))
    assert np.array_equal(other.describe(points), net.describe(points))
    # A corrupt file is refused naming it, and nothing is written.
    bad = tmp_path / "bad.dscm"
    data = bytearray(shipped.read_bytes())
    data[100] ^= 0xFF
    bad.write_bytes(bytes(data))
    out = tmp_path / "out.dscm"
    res = run(bad, out, 0.5)
    assert res.returncode != 0 and "checksum" in res.stderr and str(bad) in res.stderr
    assert not out.exists()
