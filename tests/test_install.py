"""A non-editable install finds its MJCF and scenario files (they live outside the package)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_carries_mjcf_and_scenarios(tmp_path):
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-compile",
            "--target",
            str(target),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    probe = (
        "import formation_mj, formation_mj.resources as r, formation_mj.spec as s;"
        "print(formation_mj.__file__); print(r.mjcf_path('diffdrive')); print(s.builtin_names());"
        "print(s.load('tvf-quadrifolium').name)"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run(
        [sys.executable, "-c", probe],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    ).stdout.splitlines()
    assert out[0].startswith(str(target))
    assert out[1].startswith(str(target)) and Path(out[1]).is_file()
    assert "tvf-quadrifolium" in out[2]
    assert out[3] == "tvf-quadrifolium"
