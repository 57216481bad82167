"""The core's cached visibility graphs are shared between threads (the API's thread pool)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_SCRIPT = """
import threading
from tcfpp_core.homotopy.reference import compute_reference_path
from tcfpp_core.homotopy.visibility import clear_graph_cache
from tcfpp_core.maps import list_maps, load_problem
problems = [load_problem(m.name) for m in list_maps()]
expected = [compute_reference_path(p).to_dict() for p in problems]
clear_graph_cache()  # the threads race to build and query the same fresh graphs
bad = []
def run(i):
    for k in range(len(problems)):
        j = (i + k) % len(problems)
        if compute_reference_path(problems[j]).to_dict() != expected[j]:
            bad.append(problems[j].name)
threads = [threading.Thread(target=run, args=(i,)) for i in range(8)]
for t in threads: t.start()
for t in threads: t.join()
print("mismatch", sorted(set(bad)) if bad else "ok")
"""


def test_concurrent_reference_paths_agree_and_do_not_crash() -> None:
    # Before the per-graph GEOS lock this crashed with SIGSEGV in about half the runs; a
    # subprocess turns a crash into a failed assertion instead of a dead test run.
    for _ in range(2):
        r = subprocess.run(
            [sys.executable, "-c", _SCRIPT], cwd=ROOT, capture_output=True, timeout=300
        )
        assert r.returncode == 0, r.stderr.decode()[-2000:]
        assert r.stdout.decode().strip() == "mismatch ok"
