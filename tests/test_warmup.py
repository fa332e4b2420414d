"""The kernels are compiled before the first solve, and that time is reported apart from it."""

import json
import os
import subprocess
import sys
from pathlib import Path

FIRST_SOLVES = """
import json, time
import numpy as np
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.solver.solve import solve
distance_m = np.arange(0.0, 2001.0, 50.0)
course = Course(distance_m=distance_m, elevation_m=0.03 * distance_m)
rider = Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004)
athlete = Physiology(cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
started = time.perf_counter()
first = solve(course, rider, athlete)
wall_s = time.perf_counter() - started
second = solve(course, rider, athlete)
print(json.dumps([first.to_dict()["compile_s"], first.solve_time_s, wall_s, second.compile_s]))
"""


def _python(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *argv], capture_output=True, text=True, timeout=300, env=os.environ
    )


def test_the_first_solve_of_a_process_reports_compile_time_apart():
    done = _python("-c", FIRST_SOLVES)
    assert done.returncode == 0, done.stderr
    compile_s, solve_s, wall_s, second_compile_s = json.loads(done.stdout)
    # a fresh process compiles the kernels or loads them from Numba's cache: more than 10 ms,
    # and not counted in the solve's own time; the second solve finds them ready
    assert compile_s > 0.01
    assert solve_s + compile_s <= wall_s + 1e-3
    assert second_compile_s < 0.01


def test_the_warm_up_command_fills_the_cache():
    done = _python("-m", "pacinglab.solver.warmup")
    assert done.returncode == 0, done.stderr
    assert "solver and simulator kernels ready in" in done.stdout


def test_make_install_runs_the_warm_up_after_the_installs():
    makefile = (Path(__file__).resolve().parents[1] / "Makefile").read_text()
    recipe = makefile.split("$(STAMP): requirements.lock pyproject.toml\n", 1)[1].split("\n\n")[0]
    lines = [line.strip() for line in recipe.splitlines()]
    warm_up = lines.index("$(BIN)/python -m pacinglab.solver.warmup")
    assert warm_up > max(i for i, line in enumerate(lines) if "pip install" in line)


def test_the_cli_prints_compile_time_beside_solve_time(cli, tmp_path, athlete):
    course = tmp_path / "course.csv"
    course.write_text("distance_m,elevation_m\n0,100\n1000,110\n2000,110\n")
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "--json")
    assert code == 0, err
    document = json.loads(out)
    assert document["compile_s"] >= 0.0 and document["solve_time_s"] > 0.0


CACHE_STATS = """
import json
import numba
from pacinglab.physics import simulate
from pacinglab.solver import dp
from pacinglab.solver.warmup import ensure_kernels_compiled
ensure_kernels_compiled()
entries = {"backward_rk4": dp.backward_rk4, "forward_rk4": dp.forward_rk4,
           "backward_paper": dp.backward_paper, "_ride": simulate._ride}
stats = {name: [sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())]
         for name, k in entries.items()}
kernels = [value for module in (dp, simulate) for value in vars(module).values()
           if isinstance(value, numba.core.registry.CPUDispatcher)]
flags = [[k.__name__, bool(k.targetoptions.get("nogil")), type(k._cache).__name__]
         for k in kernels]
print(json.dumps({"stats": stats, "flags": flags}))
"""


def test_the_kernels_release_the_gil_and_a_new_process_loads_them_from_the_cache():
    # the warm-up (as `make install` runs it) fills the cache; a second process then loads
    # each kernel Python calls from it (hits, no misses: compiling again would be a miss),
    # so `nogil=True` left the cache working; and every kernel releases the GIL while it runs
    # (`benchmarks/bench_gil.py` measures what that gives other threads)
    assert _python("-m", "pacinglab.solver.warmup").returncode == 0
    done = _python("-c", CACHE_STATS)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["stats"] == {name: [1, 0] for name in report["stats"]}, report["stats"]
    assert len(report["flags"]) >= 10
    assert all(nogil and cache == "FunctionCache" for _, nogil, cache in report["flags"]), report
