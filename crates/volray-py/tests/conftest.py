"""Shared fixtures: the `volray` command-line binary (the CLI the Python images must equal) and
small volumes."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def volray_cli() -> str:
    """The CLI binary: $VOLRAY_CLI, else the workspace's, built with cargo when missing."""
    explicit = os.environ.get("VOLRAY_CLI")
    if explicit:
        return explicit
    for profile in ("release", "debug"):
        candidate = REPO / "target" / profile / "volray"
        if candidate.exists():
            return str(candidate)
    cargo = shutil.which("cargo")
    assert cargo, "the CLI equivalence tests need the volray binary: set VOLRAY_CLI or install cargo"
    subprocess.run([cargo, "build", "-p", "volray-cli"], cwd=REPO, check=True)
    return str(REPO / "target" / "debug" / "volray")


def blob(n: int = 32, dtype=np.float32) -> np.ndarray:
    """A Gaussian blob with a denser off-centre lump, (z, y, x) C order, values 0..1 (or the
    integer type's range)."""
    z, y, x = np.mgrid[-1 : 1 : n * 1j, -1 : 1 : n * 1j, -1 : 1 : n * 1j]
    f = np.exp(-3 * (x * x + y * y + z * z)) * 0.6 + 0.4 * np.exp(
        -20 * ((x - 0.4) ** 2 + (y + 0.2) ** 2 + z * z)
    )
    if np.issubdtype(dtype, np.integer):
        return np.round(f * np.iinfo(dtype).max * 0.9).astype(dtype)
    return f.astype(dtype)


def read_pfm(path) -> np.ndarray:
    """A PFM file as (h, w, 3) float32, top row first."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        assert kind == b"PF", kind
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1]
