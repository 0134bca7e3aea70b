"""The nonlinear programs load from JAX's persistent compilation cache in a second process.

Two fresh processes share one empty cache directory (`jaxsusp.enable_compilation_cache`).
Each runs `simulate`, `frequency_response`, the random-road SDE, `optimum_orifice`
and the explorer's program, counting JAX's own events (`jax.monitoring`) call by
call: every program JAX compiles or loads (``/jax/core/compile/backend_compile_duration``)
and the persistent cache's ``cache_hits`` and ``cache_misses``. The first process
compiles (misses) and fills the directory; in the second every program of every call
is a cache hit, and the results are the same bits.

Since jax 0.11 the cache also keeps programs that hold host callbacks (diffrax's
runtime checks on traced times, ``equinox.error_if``, ``jax.debug.print``): the
programs of `simulate` and of the SDE do. An older jax compiles those again in each
process (they have no cache key, so no hit and no miss), and there they are skipped.
"""

import json
import os
import subprocess
import sys
import textwrap

import jax
import pytest

_CALLBACKS_CACHED = tuple(int(p) for p in jax.__version__.split(".")[:2]) >= (0, 11)
_NEEDS_CALLBACKS = ("simulate", "random_road_response")

_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import jax
    import numpy as np

    counts = {"programs": 0, "hits": 0, "misses": 0}
    NAMES = {"/jax/compilation_cache/cache_hits": "hits",
             "/jax/compilation_cache/cache_misses": "misses",
             "/jax/core/compile/backend_compile_duration": "programs"}

    def listen(event, *args, **kwargs):
        if event in NAMES:
            counts[NAMES[event]] += 1

    jax.monitoring.register_event_listener(listen)
    jax.monitoring.register_event_duration_secs_listener(listen)
    import jaxsusp
    from jaxsusp import nonlinear as nl

    jaxsusp.enable_compilation_cache(sys.argv[1])
    car = jaxsusp.QuarterCar.paper_table1()

    def explorer():
        from jaxsusp.views.explorer import snapshot
        return snapshot(jaxsusp.Design(0.15, 5.18, 0.2, 1.8)).U

    calls = {
        "simulate": lambda: nl.simulate(car, nl.Orifice(5e-9), nl.step(0.01), 0.3, n_save=11).z_s,
        "frequency_response": lambda: nl.frequency_response(
            car, nl.Orifice(5e-9), 2e-3, [1.0, 2.0]).z_s,
        "random_road_response": lambda: nl.random_road_response(
            car, nl.Orifice(5e-9), "B", 10.0, duration=1.5, n_paths=2,
            key=jax.random.key(0), burn_in=0.5).acc_wk_rms,
        "optimum_orifice": lambda: jaxsusp.optimise.optimum_orifice(
            car, 1e-3, [1.0, 2.0], max_iterations=1).C,
        "explorer": explorer,
    }
    out = {}
    for name in sys.argv[2:]:
        before = dict(counts)
        value = np.asarray(jax.block_until_ready(calls[name]()), dtype=float)
        out[name] = {k: counts[k] - before[k] for k in counts}
        out[name]["value"] = value.ravel().tolist()
    print(json.dumps(out))
    """
)


def _run(cache, names):
    env = dict(os.environ, JAX_PLATFORMS="cpu", JAXSUSP_FIRST_CALL_NOTICE_S="inf")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    p = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(cache), *names],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


_PROGRAMS = (
    "simulate", "frequency_response", "random_road_response", "optimum_orifice", "explorer"
)  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The two processes' counts and values, by program."""
    pytest.importorskip("panel", reason="the explorer needs the app extra")
    cache = tmp_path_factory.mktemp("xla")
    names = [n for n in _PROGRAMS if _CALLBACKS_CACHED or n not in _NEEDS_CALLBACKS]
    first = _run(cache, names)
    assert any(cache.iterdir()), "nothing was written to the cache"
    return first, _run(cache, names)


@pytest.mark.slow
@pytest.mark.parametrize("name", _PROGRAMS)
def test_a_second_process_loads_the_program_from_the_cache(runs, name):
    if name in _NEEDS_CALLBACKS and not _CALLBACKS_CACHED:
        pytest.skip(f"jax {jax.__version__} < 0.11 does not cache programs with host callbacks")
    first, second = runs[0][name], runs[1][name]
    assert first["misses"] > 0, first  # compiled in the first process
    # every program of the call in the second process came from the cache
    assert second["programs"] > 0 and second["hits"] == second["programs"], second
    assert second["misses"] == 0, second
    assert second["value"] == first["value"]
    assert all(v == v for v in first["value"]), first  # not NaN
