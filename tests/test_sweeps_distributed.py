"""Sweeps to Zarr on Dask: equal to local runs bit for bit, after faults, and read by xarray.

A `LocalCluster` runs in the test process; a `dask scheduler` and two
`dask worker` processes on 127.0.0.1 are driven through the command line, one
worker is SIGKILLed mid-sweep, and the client is SIGKILLed and resumed.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from jaxsusp import cli
from jaxsusp.sweeps import load_spec, load_sweep, run_spec

xr = pytest.importorskip("xarray")
distributed = pytest.importorskip("distributed")

SPEC = """
[axes]
eps1 = {{ values = [0.15, 0.2] }}
eps2 = {{ geomspace = [1.05, 20.0, {n2}] }}
eps4 = {{ geomspace = [0.02, 20.0, {n4}] }}
[fixed]
eps3 = {eps3}
"""


def _spec(tmp_path, name="spec.toml", n2=13, n4=11, eps3=0.2):
    path = tmp_path / name
    path.write_text(SPEC.format(n2=n2, n4=n4, eps3=eps3))
    return path


def _local(tmp_path, spec, chunk_size):
    return run_spec(spec, tmp_path / "local.npz", chunk_size=chunk_size, progress=False).result


def _assert_same(store, ref):
    got = load_sweep(store)
    assert got.axes == ref.axes
    for name in ("U", "Phi", "gamma"):
        assert np.array_equal(getattr(got, name), getattr(ref, name), equal_nan=True), name


def _markers(store):
    done = Path(store) / ".jaxsusp" / "done"
    return len(list(done.iterdir())) if done.is_dir() else 0


def test_local_cluster_equals_local_run_and_opens_in_xarray(tmp_path):
    spec = load_spec(_spec(tmp_path))
    ref = _local(tmp_path, spec, 30)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        run = run_spec(spec, tmp_path / "out.zarr", chunk_size=30, progress=False, scheduler=client)
    assert run.n_chunks == 14 and run.computed_designs == spec.size and run.nonfinite == 0
    _assert_same(tmp_path / "out.zarr", ref)

    ds = xr.open_zarr(tmp_path / "out.zarr")
    assert ds.U.dims == ("eps1", "eps2", "eps4") and set(ds.data_vars) == {"U", "Phi", "gamma"}
    for axis in ref.axes:
        assert np.array_equal(ds[axis].values, ref.coords[axis])
    assert float(ds.eps3) == 0.2
    assert ds.attrs["spec_digest"] == spec.digest
    meta = json.loads(ds.attrs["jaxsusp_metadata"])
    assert meta["spec"] == spec.source and "jax" in meta and "numpy" in meta
    assert ds.attrs["jaxsusp"]["chunk_size"] == 30
    # The same spec as .npz, converted: the same Dataset.
    xr.testing.assert_identical(ds.load().drop_attrs(), ref.to_xarray().drop_attrs())


def test_in_process_zarr_equals_npz_and_resume_is_a_no_op(tmp_path):
    spec = load_spec(_spec(tmp_path, n2=7, n4=5))
    ref = _local(tmp_path, spec, 8)
    run = run_spec(spec, tmp_path / "out.zarr", chunk_size=8, progress=False)
    assert run.computed_designs == spec.size
    _assert_same(tmp_path / "out.zarr", ref)
    again = run_spec(spec, tmp_path / "out.zarr", resume=True, progress=False)
    assert again.computed_designs == 0 and again.resumed_chunks == again.n_chunks


def test_store_of_another_spec_or_chunk_size_is_refused(tmp_path, capsys):
    a, b = _spec(tmp_path, "a.toml"), _spec(tmp_path, "b.toml", eps3=0.25)
    out = tmp_path / "out.zarr"
    assert cli.main(["sweep", str(a), "-o", str(out), "--chunk-size", "50", "--no-progress"]) == 0
    assert cli.main(["sweep", str(b), "-o", str(out), "--no-progress"]) == 2
    assert "exists" in capsys.readouterr().err
    assert cli.main(["sweep", str(b), "-o", str(out), "--resume", "--no-progress"]) == 2
    assert "different spec" in capsys.readouterr().err
    assert cli.main(["sweep", str(a), "-o", str(out), "--resume", "--chunk-size", "7"]) == 2
    assert "differs" in capsys.readouterr().err
    (tmp_path / "plain.zarr").mkdir()
    (tmp_path / "plain.zarr" / "zarr.json").write_text('{"node_type": "group"}')
    assert cli.main(["sweep", str(a), "-o", str(tmp_path / "plain.zarr"), "--resume"]) == 2
    assert "not a jaxsusp sweep store" in capsys.readouterr().err


# --- a cluster of processes on 127.0.0.1 ---------------------------------------------------------


def _stop(proc):
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=30)


def _wait(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A `dask scheduler` and two `dask worker` processes (no nanny: a kill is final)."""
    tmp = tmp_path_factory.mktemp("cluster")
    sched_file = tmp / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [
                *dask,
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(sched_file),
            ],
            **quiet,
        )
    ]
    try:
        _wait(sched_file.exists, 60, "the scheduler")
        address = json.loads(sched_file.read_text())["address"]
        worker = [sys.executable, "-m", "distributed.cli.dask_worker", address]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        *worker,
                        "--nthreads",
                        "1",
                        "--no-nanny",
                        "--no-dashboard",
                        "--host",
                        "127.0.0.1",
                    ],
                    **quiet,
                )
            )
        with distributed.Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1:]
    finally:
        for proc in reversed(procs):
            _stop(proc)


def _cli(spec, out, *extra):
    cmd = [sys.executable, "-m", "jaxsusp", "sweep", str(spec), "-o", str(out), "--no-progress"]
    return [*cmd, *extra]


@pytest.mark.slow
def test_client_sigkill_then_resume_computes_only_missing_chunks(tmp_path, cluster):
    address, _ = cluster
    spec = _spec(tmp_path, n2=60, n4=50)  # 6000 designs, 60 chunks of 100
    out = tmp_path / "out.zarr"
    proc = subprocess.Popen(
        _cli(spec, out, "--scheduler", address, "--chunk-size", "100"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        _wait(lambda: _markers(out) >= 3 or proc.poll() is not None, 180, "three chunks")
        assert proc.poll() is None, proc.stderr.read().decode()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        _stop(proc)
    time.sleep(1.0)  # tasks already running when the client died may still finish
    before = _markers(out)
    assert 3 <= before < 60, before
    assert not (out / ".jaxsusp" / "complete").exists()
    with pytest.raises(ValueError, match="unfinished"):
        load_sweep(out)
    done = subprocess.run(
        _cli(spec, out, "--scheduler", address, "--resume"),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    resumed = int(done.stdout.split(", ")[1].split()[0])
    assert before <= resumed < 60, done.stdout
    _assert_same(out, _local(tmp_path, load_spec(spec), 100))


def test_worker_sigkill_mid_sweep_still_finishes_bit_for_bit(tmp_path, cluster):
    address, workers = cluster
    spec = _spec(tmp_path, n2=60, n4=50)
    out = tmp_path / "out.zarr"
    proc = subprocess.Popen(
        _cli(spec, out, "--scheduler", address, "--chunk-size", "100"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _wait(lambda: _markers(out) >= 3 or proc.poll() is not None, 180, "three chunks")
        assert proc.poll() is None, proc.stderr.read()
        os.kill(workers[0].pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        _stop(proc)
    assert workers[0].wait(timeout=30) == -signal.SIGKILL
    assert proc.returncode == 0, stderr
    assert "designs     6,000" in stdout
    _assert_same(out, _local(tmp_path, load_spec(spec), 100))


# --- nonlinear sweeps through the same engine ----------------------------------------------------

NONLINEAR = {
    "axes": {"C": [2e-9, 8e-9], "frequency": [1.0, 3.0]},
    "fixed": {"amplitude": 0.01},
    "options": {"model": "nonlinear", "tol": 1e-3, "max_periods": 40},
    "car": {"m_s": 300.0},
}


def test_nonlinear_sweep_equals_one_batched_frequency_response(tmp_path):
    import jaxsusp
    from jaxsusp.nonlinear import Orifice, frequency_response

    local = run_spec(NONLINEAR, tmp_path / "nl.npz", chunk_size=2, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        run_spec(NONLINEAR, tmp_path / "nl.zarr", chunk_size=2, progress=False, scheduler=client)
    car = jaxsusp.QuarterCar(m_s=300.0)
    C, f = np.array([2e-9, 8e-9])[:, None], np.array([1.0, 3.0])[None, :]
    ref = frequency_response(car, Orifice(C, 0.3), 0.01, f, tol=1e-3, max_periods=40)
    got = load_sweep(tmp_path / "nl.zarr")
    assert got.axes == ("C", "frequency") and got.converged.dtype == bool
    for name in ("z_s", "z_u", "travel", "tyre_force", "converged", "status"):
        assert np.array_equal(getattr(local.result, name), np.asarray(getattr(ref, name))), name
        assert np.array_equal(getattr(got, name), getattr(local.result, name)), name
    ds = xr.open_zarr(tmp_path / "nl.zarr")
    assert set(ds.data_vars) == {"z_s", "z_u", "travel", "tyre_force", "converged", "status"}
    assert ds.z_s.dims == ("C", "frequency") and float(ds.amplitude) == 0.01
    assert ds.C.attrs["units"] == "m^3/(s Pa)" and float(ds.V_20) == car.V_20
