"""A log whose writer was killed while it rewrote the root group's indexes (a SIGKILL log of
``test_log_faults.py::test_50_sigkills…``, kept gzipped): its attribute and link blocks fail
HDF5's checksum. In SWMR read mode HDF5 retried each such read 100 times with doubling
sleeps, so ``mtvsim info`` hung; now the reader bounds the retries
(:mod:`mtvsim.io.h5swmr`), reads the root attributes by name and says the index is damaged.
"""

import gzip
import json
import subprocess
import sys
from pathlib import Path

from mtvsim.io.log import open_log

DATA = Path(__file__).parent / "data" / "killed_log_damaged_root.h5.gz"


def _unpacked(tmp_path: Path) -> Path:
    path = tmp_path / "killed.h5"
    path.write_bytes(gzip.decompress(DATA.read_bytes()))
    return path


def test_a_damaged_root_index_reads_as_running_with_no_tables(tmp_path):
    path = _unpacked(tmp_path)
    with open_log(path) as log:
        assert log.damaged and "checksum" in log.damaged
        assert log.status == "running"
        assert log.attrs["schema_version"] == 2 and log.attrs["seed"] == 2
        assert log.datasets() == [] and log.groups() == [] and not log.has("vehicle")


def test_info_on_it_answers_instead_of_hanging(tmp_path):
    path = _unpacked(tmp_path)
    cmd = [sys.executable, "-m", "mtvsim.cli", "info", str(path), "--json"]
    # The timeout is the regression's failure mode (it hung), not a timing assertion.
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["status"] == "running" and doc["datasets"] == {}
