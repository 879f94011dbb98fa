"""A real single-node SLURM for the cluster tests, up for the session, stopped by PID.

Where the packages are missing this fails (make system-deps installs them); it
never skips: cluster submission is a core use of the workflow.
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import slurm_cluster


@pytest.fixture(scope="session")
def slurm(tmp_path_factory):
    missing = slurm_cluster.missing_programs()
    if missing:
        pytest.fail(f"SLURM test cluster: programs {missing} are missing. Install the Debian "
                    f"packages {slurm_cluster.PACKAGES} (`make system-deps`, as root).",
                    pytrace=False)
    cluster = slurm_cluster.Cluster(tmp_path_factory.mktemp("slurm"))
    try:
        cluster.start()
    except slurm_cluster.ClusterError as exc:
        pytest.fail(f"SLURM test cluster did not come up: {exc}\n(state and logs: {cluster.root})",
                    pytrace=False)
    try:
        yield cluster
    finally:
        cluster.stop()
