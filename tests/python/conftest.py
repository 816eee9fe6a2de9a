"""Fixtures of the Python tests: scans simulated by the dsc CLI of this build (DSC_CLI) along the
shipped KITTI 07 trajectory, and the real scans of ../shared/data where present (DSC_SHARED_DATA)."""
import os
import pathlib
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("DSC_CLI", "")
    if not path or not os.access(path, os.X_OK):
        pytest.skip("DSC_CLI (the dsc binary of this build) not given")
    return path


@pytest.fixture(scope="session")
def sim_sequence(cli, tmp_path_factory):
    """12 frames at the start of KITTI 07, rendered by `dsc simulate` (a KITTI-layout folder)."""
    import dsc

    out = tmp_path_factory.mktemp("sim") / "07"
    seq = pathlib.Path(dsc.data_dir()) / "kitti" / "sequences" / "07"
    r = subprocess.run([cli, "simulate", "--sequence", str(seq), "--frames", "0:12", "--out", str(out)],
                       capture_output=True, text=True)
    if r.returncode != 0 and "simulate" in r.stderr and "not" in r.stderr:
        pytest.skip("this build has no simulator")
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def real_sequence():
    root = pathlib.Path(os.environ.get("DSC_SHARED_DATA", "../shared/data"))
    seq = root / "kitti" / "sequences" / "00"
    if not (seq / "velodyne" / "000000.bin").exists():
        pytest.skip("../shared/data absent")
    return seq
