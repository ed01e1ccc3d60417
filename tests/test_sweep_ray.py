"""Sweeps as Ray tasks: the pool's rows bit for bit, the journal and --resume, Ctrl-C, and Ray
imported only when asked for. One local Ray instance (2 CPUs, loopback) for the whole module,
started by the one test that needs it (tests spread over processes would each start one)."""

import json
import os
import subprocess
import sys

from formation_mj.cli import main
from formation_mj.sweep import RayRunner, execute, plan

SWEEP = ["sweep", "circle-st-uniform", "--plant", "ideal", "--seeds", "4", "--duration", "0.5"]


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_a_sweep_on_ray_is_the_pool_sweep_and_resumes_after_ctrl_c(tmp_path, monkeypatch, capsys):
    import formation_mj.sweep as sweep_mod

    # rows with errors too: k_r = 1000 diverges
    jobs, _ = plan("circle-et-uniform", "ideal", [0, 1, 2], grid=["law.k_r=0.002,1000"], duration=1)
    pool = execute(jobs, 1)  # in this process: test_sweep shows a pool's rows are the same
    assert main([*SWEEP, "--workers", "1", "--out", str(tmp_path / "whole")]) == 0
    with RayRunner(2) as ray_runner:
        assert ray_runner.cpus == 2
        on_ray = execute(jobs, 2, backend=ray_runner)
        assert json.dumps(_strip(on_ray)) == json.dumps(_strip(pool))
        assert [r["error"] is not None for r in on_ray] == [False] * 3 + [True] * 3
        # seed 002 in batches: 72 short runs, two chunks on Ray, one in this process
        grid = ["law.topology=chain,cycle", "law.k1=0.1,1.0,3.0", "law.k2=0.1,1.0,3.0",
                "law.k_omega=0.3,3.0", "law.mu=0.3,3.0"]  # fmt: skip
        batched, _ = plan("observer-square-circle", "ideal", [0], grid=grid, duration=0.5)
        assert json.dumps(_strip(execute(batched, 2, backend=ray_runner))) == json.dumps(
            _strip(execute(batched, 1))
        )

        class Started:  # the CLI's RayRunner: the instance started here
            def __init__(self, workers, address):
                assert address is None

            def __enter__(self):
                return ray_runner

            def __exit__(self, *exc):
                pass

        monkeypatch.setattr(sweep_mod, "RayRunner", Started)
        add = sweep_mod.Journal.add

        def add_then_interrupt(self, row):
            add(self, row)
            if len(self.rows) == 2:
                raise KeyboardInterrupt

        monkeypatch.setattr(sweep_mod.Journal, "add", add_then_interrupt)
        out = tmp_path / "cut"
        capsys.readouterr()
        assert main([*SWEEP, "--ray", "--out", str(out)]) == 130  # the pending tasks cancelled
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "2 of 4 runs kept" in err[0] and "--resume" in err[0]
        monkeypatch.setattr(sweep_mod.Journal, "add", add)
        assert main([*SWEEP, "--ray", "--out", str(out), "--resume"]) == 0
    assert "on Ray (2 CPUs)" in capsys.readouterr().out
    assert (out / "sweep.json").read_bytes() == (tmp_path / "whole" / "sweep.json").read_bytes()
    journal = [json.loads(line)["job"] for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(journal) == [0, 1, 2, 3]  # nothing run twice


def test_an_unreachable_ray_address_is_one_line_and_writes_nothing(tmp_path):
    """Ray's own connection timeouts cut to a second a stage (sweep.RAY_CONNECT_KNOBS are 3 s)."""
    env = {**os.environ, **{name: "1" for name in ("RAY_gcs_rpc_server_connect_timeout_s",
                                                    "RAY_py_gcs_connect_timeout_s")}}  # fmt: skip
    out = tmp_path / "mc"
    args = [*SWEEP, "--ray-address", "127.0.0.1:1", "--out", str(out)]
    done = subprocess.run(
        [sys.executable, "-m", "formation_mj.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "--ray-address 127.0.0.1:1: cannot reach a Ray cluster" in done.stderr
    assert not list(tmp_path.iterdir())


def test_ray_missing_is_one_line_naming_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray: ImportError
    assert main([*SWEEP, "--ray", "--out", str(tmp_path / "mc")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'formation-mj[ray]'" in err
    assert not list(tmp_path.iterdir())


def test_list_run_and_a_pool_sweep_import_no_ray(tmp_path):
    probe = (
        "import sys, contextlib, io\n"
        "from formation_mj.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['list'])\n"
        "    main(['run', 'circle-et-uniform', '--plant', 'ideal', '--duration', '0.1'])\n"
        "    main(['sweep', 'circle-et-uniform', '--seeds', '2', '--duration', '0.1',\n"
        f"          '--workers', '2', '--out', {str(tmp_path / 'mc')!r}])\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'ray'))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "[]"
