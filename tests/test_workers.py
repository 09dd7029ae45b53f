"""The worker pool: timeout path, fallback chain, partial failure, and no child left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _hang_jobs import hang_unless_fallback  # noqa: E402

from ffc_cad.workers import run_with_fallbacks, worker_pool  # noqa: E402


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie still answers kill(0): look at its state
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except FileNotFoundError:
        return False


def wait_dead(pids: list[int], seconds: float = 10.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


def test_hung_attempt_is_killed_and_the_next_attempt_runs(tmp_path: Path) -> None:
    jobs = [(str(tmp_path), "ok"), (str(tmp_path), "ok"), (str(tmp_path), "small"), (str(tmp_path), "broken")]
    t0 = time.monotonic()
    with worker_pool(2) as pool:
        out = run_with_fallbacks(pool, hang_unless_fallback, jobs, ["gmsh-hang", "second", "third"], budget_s=6.0)
    wall = time.monotonic() - t0
    # the hung first attempt of every job got a third of the budget, then the chain went on
    for o in out:
        assert o.failures[0] == ("gmsh-hang", "did not finish within 2.0 s of CPU time")
    assert [o.ok for o in out] == [True, True, False, False]
    assert out[0].attempt == "second" and out[1].attempt == "second"
    assert out[2].error == "too small for key points" and len(out[2].failures) == 2  # final: no third try
    assert out[3].error == "cannot mesh with third" and [f[0] for f in out[3].failures] == ["gmsh-hang", "second",
                                                                                           "third"]
    assert all(o.seconds >= 2.0 and o.cpu_seconds >= 2.0 for o in out)
    assert wall < 30
    # every worker that ever ran, including the killed ones with gmsh in them, is gone
    pids = [int(p.name) for p in tmp_path.iterdir()]
    assert len(pids) >= 4  # 4 hung attempts killed, so at least 4 distinct worker processes
    assert wait_dead(pids) == []


def test_a_waiting_attempt_is_stopped_by_the_wall_clock_net(tmp_path: Path) -> None:
    from ffc_cad.workers import WALL_PER_CPU

    with worker_pool(1) as pool:
        (out,) = run_with_fallbacks(pool, hang_unless_fallback, [(str(tmp_path), "ok")], ["sleep-hang", "second"],
                                    budget_s=1.0)
    assert out.ok and out.attempt == "second"
    (name, reason), = out.failures
    # half the CPU budget, stopped at WALL_PER_CPU times that on the wall clock, having used almost no CPU
    assert name == "sleep-hang" and reason.startswith(f"did not finish within {0.5 * WALL_PER_CPU:.1f} s of wall clock")
    assert out.cpu_seconds == pytest.approx(0.5, abs=0.01) and out.seconds >= 0.5 * WALL_PER_CPU


def test_a_busy_machine_does_not_change_which_attempt_succeeds(tmp_path: Path) -> None:
    """An attempt that needs 1.2 s of CPU with a 2 s share succeeds though the machine is so loaded
    that it takes longer than 2 s of wall clock: the budget counts its work, not the clock."""
    n_load = 3 * (os.cpu_count() or 1)  # three CPU-bound processes per core besides the worker
    load = [subprocess.Popen([sys.executable, "-c", "import time\nend = time.time() + 30\nwhile time.time() < end: pass"])
            for _ in range(n_load)]
    try:
        with worker_pool(1) as pool:
            t0 = time.monotonic()
            (out,) = run_with_fallbacks(pool, hang_unless_fallback, [(str(tmp_path), "ok")], ["busy-1.2", "second"],
                                        budget_s=4.0)
            wall = time.monotonic() - t0
    finally:
        for p in load:
            p.kill()
            p.wait()
    assert out.ok and out.attempt == "busy-1.2", out.failures
    assert out.cpu_seconds == pytest.approx(1.2, abs=0.3)
    assert wall > 2.0  # the load really stretched it past its share of the clock


def test_results_do_not_depend_on_the_number_of_workers(tmp_path: Path) -> None:
    jobs = [(str(tmp_path), k) for k in ("ok", "small", "ok", "broken", "ok")]
    runs = []
    for n in (1, 3):
        with worker_pool(n) as pool:
            out = run_with_fallbacks(pool, hang_unless_fallback, jobs, ["first", "second"], budget_s=20)
        runs.append([(o.ok, o.error, o.attempt) for o in out])
    assert runs[0] == runs[1]
    assert runs[0][1] == (False, "too small for key points", None)


SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from _hang_jobs import hang_unless_fallback
    from ffc_cad.workers import run_with_fallbacks, worker_pool

    if __name__ == "__main__":
        with worker_pool(2) as pool:
            run_with_fallbacks(pool, hang_unless_fallback, [({folder!r}, "ok")] * 2, ["gmsh-hang"], budget_s=600)
""")


def test_ctrl_c_leaves_no_worker_and_no_gmsh(tmp_path: Path) -> None:
    folder = tmp_path / "pids"
    folder.mkdir()
    script = tmp_path / "run.py"
    script.write_text(SCRIPT.format(tests=str(Path(__file__).resolve().parent), folder=str(folder)))
    # started as from a terminal: a shell without job control (CI started in the background, `cmd &`)
    # starts its children with SIGINT ignored, and Python then installs no Ctrl-C handler at all
    proc = subprocess.Popen([sys.executable, str(script)], env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while len(list(folder.iterdir())) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        pids = [int(p.name) for p in folder.iterdir()]
        assert len(pids) == 2, "both workers should be hanging in gmsh"
        time.sleep(0.5)
        assert all(alive(p) for p in pids)
        proc.send_signal(signal.SIGINT)  # Ctrl-C reaches the parent only: it must kill its workers
        assert proc.wait(timeout=30) != 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert wait_dead(pids) == []


CLASSIFY_TWICE = textwrap.dedent("""
    import glob
    import ffc_cad

    for _ in range(2):  # the second call reuses the workers of the first
        report = ffc_cad.classify({part!r}, {fmap!r})
    kids = set()
    for f in glob.glob("/proc/self/task/*/children"):
        kids |= {{int(p) for p in open(f).read().split()}}
    print("LABELS", sorted(report.labels().values()))
    print("KIDS", " ".join(map(str, sorted(kids))))
""")


def test_shared_workers_are_reused_and_gone_when_the_script_ends(tmp_path: Path, samples_dir: Path) -> None:
    script = tmp_path / "classify.py"  # no __main__ guard, as in the API examples
    script.write_text(CLASSIFY_TWICE.format(part=str(samples_dir / "lever.step"),
                                            fmap=str(samples_dir / "lever.features.json")))
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600,
                         env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), FFC_WORKERS="2"))
    assert res.returncode == 0, res.stderr
    lines = dict(ln.split(" ", 1) for ln in res.stdout.splitlines() if ln.startswith(("LABELS", "KIDS")))
    kids = [int(p) for p in lines["KIDS"].split()]
    assert len(kids) >= 2  # the two workers (and multiprocessing's resource tracker), still there
    assert wait_dead(kids) == []


def _worker_children() -> set[int]:
    """Spawned worker processes of this process (not multiprocessing's resource tracker)."""
    kids: set[int] = set()
    for f in Path("/proc/self/task").glob("*/children"):
        for pid in map(int, f.read_text().split()):
            try:
                if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes():
                    kids.add(pid)
            except FileNotFoundError:
                pass
    return kids


def test_real_gmsh_loop_is_killed_and_brepmesh_takes_over(tmp_path: Path) -> None:
    """tests/data/gmsh_loop_bump.brep: a generated B-spline bump on which gmsh 4.15 never returns."""
    import shutil
    import threading

    import numpy as np

    from ffc_cad.featurejobs import FeatureJob, import_worker_modules, run_feature_job
    from ffc_cad.params import Params

    brep = tmp_path / "bump.brep"
    shutil.copy(Path(__file__).parent / "data" / "gmsh_loop_bump.brep", brep)
    job = FeatureJob(str(brep), (21,), 534.58, 0.5, Params().to_dict(), "bump")
    seen: set[int] = set()
    stop = threading.Event()
    before = _worker_children()  # e.g. the shared pool an earlier test of this process left waiting

    def watch() -> None:
        while not stop.is_set():
            seen.update(_worker_children() - before)
            time.sleep(0.2)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        with worker_pool(1, initializer=import_worker_modules) as pool:
            (out,) = run_with_fallbacks(pool, run_feature_job, [job], ["gmsh-frontal-delaunay", "occt-brepmesh"],
                                        budget_s=60)
    finally:
        stop.set()
        watcher.join()
    if out.attempt == "gmsh-frontal-delaunay":
        import gmsh

        pytest.skip(f"gmsh {gmsh.__version__} meshes this bump; the stand-in tests cover the timeout path")
    assert out.ok, out.failures
    assert out.attempt == "occt-brepmesh"
    assert out.failures == [("gmsh-frontal-delaunay", "did not finish within 30.0 s of CPU time")]  # gmsh loops computing
    mesh = out.value.mesh
    p = mesh.vertices[mesh.triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    # the whole face, not a fragment: the remeshed area came out 2.9 % short once (519.2, in a full
    # fresh-clone CI run) and within 2 % in every run of the test alone, idle or loaded
    assert area == pytest.approx(534.58, rel=0.05)
    assert 0.35 < mesh.edge_stats()["mean"] < 0.65
    assert len(out.value.descriptor.keypoints) >= 10
    assert len(seen) >= 2  # the worker killed with gmsh inside, and its successor
    assert wait_dead(sorted(seen)) == []
