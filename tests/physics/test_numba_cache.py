"""The kernels' on-disk cache: stamped with every kernel file (no stale cross-file code), and a
read-only, unwritable or damaged cache is a warning, never an error.

The fallback tests run in subprocesses (a damaged cache must not be able to take pytest down).
They cannot rely on file permissions alone (root ignores them), so an unusable directory is
also made impossible to create: a plain file stands where the directory would be.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tether_gym import _numba_cache
from tether_gym.physics import advance
from tether_gym.physics.integrate import rk4

pytestmark = pytest.mark.skipif(not advance.AVAILABLE, reason="numba not installed")

REPO = Path(__file__).resolve().parents[2]


def test_every_kernel_uses_the_package_locator():
    from tether_gym.tasks import get_task

    deploy = get_task("deploy").kernels
    kernels = [
        rk4.step_one,
        advance.advance_one,
        advance._advance_serial,
        advance._advance_parallel,
        deploy.step_serial,
        deploy.step_parallel,
        deploy.update,
        deploy.reset_rows,
    ]
    for f in kernels:
        assert isinstance(f._cache, _numba_cache.KernelCache), f"{f.py_func.__name__}"
        locator = f._cache._impl.locator
        assert getattr(locator, "_tether_gym", False), f"{f.py_func.__name__}: {locator!r}"
        # One stamp for all: editing either kernel file invalidates every cached kernel.
        assert locator.get_source_stamp() == _numba_cache._combined_stamp()


def test_other_functions_keep_numba_default_cache(tmp_path):
    import numba

    src = tmp_path / "other_module.py"
    src.write_text("def f(x):\n    return x + 1\n")
    import importlib.util

    spec = importlib.util.spec_from_file_location("other_module", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    disp = numba.njit(cache=True)(mod.f)
    assert disp(1) == 2
    assert not isinstance(disp._cache, _numba_cache.KernelCache)
    assert not getattr(disp._cache._impl.locator, "_tether_gym", False)


def test_temp_fallback_refuses_a_directory_others_can_write(tmp_path, monkeypatch):
    """Cached kernels are pickles: a temp directory someone else could plant files in is not
    used."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    root = Path(_numba_cache._private_temp_root())
    assert root.parent == tmp_path and stat.S_IMODE(root.stat().st_mode) == 0o700
    root.chmod(0o777)
    with pytest.raises(OSError, match="not a private directory"):
        _numba_cache._private_temp_root()


# ------------------------------------------------------------------ a small module, in children
_CHILD = """
import json, sys, tempfile, warnings
sys.path.insert(0, {repo!r})
if {tempdir!r} is not None:
    tempfile.tempdir = {tempdir!r}
sys.path.insert(0, {moddir!r})
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from tether_gym import _numba_cache
    import small as mod
    funcs = [_numba_cache.njit(cache=True)(getattr(mod, f"f{{i}}")) for i in range({n})]
    results = [f(2.0) for f in funcs]
print(json.dumps({{
    "results": results,
    "hits": [sum(f.stats.cache_hits.values()) for f in funcs],
    "misses": [sum(f.stats.cache_misses.values()) for f in funcs],
    "paths": [f.stats.cache_path for f in funcs],
    "warnings": [str(w.message) for w in caught if w.category is _numba_cache.CacheWarning],
    "other_warnings": [str(w.message) for w in caught
                       if w.category is not _numba_cache.CacheWarning],
}}))
"""
N_FUNCS = 6


def _small_module(directory: Path) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    src = directory / "small.py"
    src.write_text("".join(f"def f{i}(x):\n    return x * {i + 1}.0 + 1.0\n\n" for i in range(6)))
    return src


def _run_child(module: Path, env_extra: dict, tempdir: str | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update(env_extra)
    code = _CHILD.format(repo=str(REPO), moddir=str(module.parent), n=N_FUNCS, tempdir=tempdir)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, f"child failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["results"] == [2.0 * (i + 1) + 1.0 for i in range(N_FUNCS)]
    return out


def _unwritable(tmp_path: Path) -> Path:
    """A path no one (root included) can create a directory at: below a plain file."""
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("")
    return blocker / "sub"


def _corrupt(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "garbage":
        path.write_bytes(os.urandom(max(len(data), 64)))
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "flipped":  # one byte in the middle: the pickle may still load
        mid = len(data) // 2
        path.write_bytes(data[:mid] + bytes([data[mid] ^ 0xFF]) + data[mid + 1 :])
    else:  # pragma: no cover
        raise ValueError(how)


def test_damaged_cache_entries_are_recompiled_and_rewritten(tmp_path):
    module = _small_module(tmp_path / "pkg")
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    first = _run_child(module, env)
    assert first["misses"] == [1] * N_FUNCS and first["warnings"] == [], first
    second = _run_child(module, env)
    assert second["hits"] == [1] * N_FUNCS and second["warnings"] == [], second

    # Damage every function's cache differently: its index or its data file, with garbage,
    # a truncation, an empty file or one flipped byte.
    cache = Path(first["paths"][0])
    damage = [
        (".nbi", "garbage"),
        (".nbi", "truncated"),
        (".nbc", "garbage"),
        (".nbc", "truncated"),
        (".nbc", "flipped"),
        (".nbi", "empty"),
    ]
    for i, (ext, how) in enumerate(damage):
        (path,) = cache.glob(f"small.f{i}-*{ext}")
        _corrupt(path, how)
    third = _run_child(module, env)
    assert third["misses"] == [1] * N_FUNCS, third
    assert len(third["warnings"]) == 1 and "unreadable numba cache" in third["warnings"][0]
    # The entries were rewritten: the next process loads every kernel without a warning.
    fourth = _run_child(module, env)
    assert fourth["hits"] == [1] * N_FUNCS and fourth["warnings"] == [], fourth


def _read_only_copy(src: Path, dst: Path) -> Path:
    """A read-only copy of a source tree whose __pycache__ directories cannot be created."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for d, _, _ in os.walk(dst):
        if not any(f.endswith(".py") for f in os.listdir(d)):
            continue
        (Path(d) / "__pycache__").write_text("")  # root ignores the permission bits
    for d, _, files in os.walk(dst, topdown=False):
        for name in files:
            Path(d, name).chmod(0o444)
        Path(d).chmod(0o555)
    return dst


def _make_writable(root: Path) -> None:
    for d, _, _ in os.walk(root):
        Path(d).chmod(0o755)


def test_no_writable_cache_directory_falls_back_to_temp_then_to_none(tmp_path):
    pkg = _read_only_copy(_small_module(tmp_path / "src").parent, tmp_path / "ro")
    module = pkg / "small.py"
    nowhere = str(_unwritable(tmp_path))
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {"HOME": nowhere, "XDG_CACHE_HOME": nowhere}
    try:
        first = _run_child(module, env, tempdir=str(tmp))
        assert len(first["warnings"]) == 1, first
        assert "caching them in" in first["warnings"][0] and str(tmp) in first["warnings"][0]
        assert all(p.startswith(str(tmp)) for p in first["paths"]), first["paths"]
        assert first["misses"] == [1] * N_FUNCS
        second = _run_child(module, env, tempdir=str(tmp))
        assert second["hits"] == [1] * N_FUNCS, second

        # Not even a temporary directory: no cache, compiled in every process, one warning.
        for _ in range(2):
            out = _run_child(module, env, tempdir=nowhere)
            assert out["misses"] == [1] * N_FUNCS and out["other_warnings"] == [], out
            assert len(out["warnings"]) == 1 and "compiled in every process" in out["warnings"][0]
    finally:
        _make_writable(pkg)


# ------------------------------------------------------------------ the package itself
_PACKAGE_CHILD = textwrap.dedent(
    """
    import json, sys, warnings
    sys.path.insert(0, {root!r})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        import tether_gym
        from tether_gym import _numba_cache
        from tether_gym.physics import Simulator, SystemConfig
        from tether_gym.physics import advance
        from tether_gym.physics.integrate import rk4
        assert tether_gym.__file__.startswith({root!r}), tether_gym.__file__
        sim = Simulator(SystemConfig.paper(wind_percentile=75.0), backend="numba")
        state = sim.equilibrium(1000.0)
        state, diag = sim.step(state, 1.0)
    print(json.dumps({{
        "length": state.cable_length.tolist(),
        "psi": state.psi.tolist(),
        "cache": advance.advance_one.stats.cache_path,
        "warnings": [str(w.message) for w in caught if w.category is _numba_cache.CacheWarning],
    }}))
    """
)


def _package_env(tmp_path: Path, tmpdir: Path) -> tuple[Path, dict]:
    """A read-only copy of the package, and an environment with HOME and XDG_CACHE_HOME
    unwritable (and TMPDIR at ``tmpdir``)."""
    root = tmp_path / "site"
    _read_only_copy(REPO / "tether_gym", root / "tether_gym")
    nowhere = str(_unwritable(tmp_path))
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update(HOME=nowhere, XDG_CACHE_HOME=nowhere, TMPDIR=str(tmpdir))
    return root, env


def test_read_only_package_imports_with_no_cache_location_at_all(tmp_path):
    """numba raised "cannot cache function ...: no locator available" at import here."""
    root, env = _package_env(tmp_path, _unwritable(tmp_path))
    code = textwrap.dedent(
        f"""
        import sys, tempfile, warnings
        sys.path.insert(0, {str(root)!r})
        tempfile.tempdir = {str(_unwritable(tmp_path))!r}  # and no temporary directory either
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import tether_gym.tasks.kernel as kernel
            from tether_gym import _numba_cache
            from tether_gym.physics import advance
            from tether_gym.physics.integrate import rk4
        assert kernel.__file__.startswith({str(root)!r}), kernel.__file__
        found = [str(w.message) for w in caught if w.category is _numba_cache.CacheWarning]
        assert len(found) == 1 and "compiled in every process" in found[0], found
        from tether_gym.tasks import get_task

        step_parallel = get_task("deploy").kernels.step_parallel
        for f in (advance.advance_one, advance._advance_parallel, step_parallel):
            assert f._cache.cache_path is None, f._cache  # numba's NullCache
        print("ok")
        """
    )
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
        )
        assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]
    finally:
        _make_writable(root)


@pytest.mark.slow  # compiles the physics kernels twice in children (about a minute)
def test_read_only_package_with_no_writable_cache_dirs_steps_then_survives_damage(tmp_path):
    """The reported failure: a read-only install, HOME and XDG_CACHE_HOME unwritable. Import
    and step work (cached in a private temp directory); garbage in that cache then only
    costs a compilation."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    root, env = _package_env(tmp_path, tmp)
    code = _PACKAGE_CHILD.format(root=str(root))

    def run() -> dict:
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600
        )
        assert proc.returncode == 0, f"child failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
        return json.loads(proc.stdout.strip().splitlines()[-1])

    try:
        first = run()
        assert first["cache"].startswith(str(tmp)), first["cache"]
        assert len(first["warnings"]) == 1 and "caching them in" in first["warnings"][0]
        entries = sorted(Path(first["cache"]).glob("*.nb[ic]"))
        assert entries, "nothing was cached"
        ways = ["garbage", "truncated", "flipped", "empty"]
        for i, path in enumerate(entries):
            _corrupt(path, ways[i % len(ways)])
        second = run()
        assert second["length"] == first["length"] and second["psi"] == first["psi"]
        assert any("unreadable numba cache" in w for w in second["warnings"]), second
    finally:
        _make_writable(root)


def test_the_stamp_is_frozen_at_first_use_in_a_process(tmp_path, monkeypatch):
    """A process compiles the source it imported: its stamp must not follow later edits of
    the files on disk, or it would save old machine code under the new source's stamp (and
    every later process would load it). A new process (an empty table) sees the edit."""
    files = [tmp_path / f"k{i}.py" for i in range(2)]
    for f in files:
        f.write_text("x = 1\n")
    monkeypatch.setattr(_numba_cache, "KERNEL_FILES", tuple(str(f) for f in files))
    monkeypatch.setattr(_numba_cache, "_stamps", {})
    extra = tmp_path / "task.py"
    extra.write_text("y = 2\n")
    first, first_extra = _numba_cache._combined_stamp(), _numba_cache._combined_stamp(str(extra))
    files[1].write_text("x = 2  # edited after import\n")
    extra.write_text("y = 3\n")
    assert _numba_cache._combined_stamp() == first
    assert _numba_cache._combined_stamp(str(extra)) == first_extra
    assert first_extra != first
    monkeypatch.setattr(_numba_cache, "_stamps", {})  # as a new process
    assert _numba_cache._combined_stamp() != first
    assert _numba_cache._combined_stamp(str(extra)) != first_extra


def _cache_file(path: Path):
    """A fresh view of the package's index + data files for one function, under ``path``."""
    cls = type(rk4.step_one._cache._cache_file)
    return cls(cache_path=str(path), filename_base="f-1.py311", source_stamp=b"stamp")


def test_two_processes_adding_entries_at_once_never_swap_their_code(tmp_path):
    """numba names an entry's data by the index's size when it is added: two processes that
    both read an index of n entries and add different keys wrote the same data file, so one
    key could load the other's code (a kernel of another task, seen as Retrieve-v2 judging by
    Deploy-v2's rule). Here each entry's file is named by its key and carries the key's
    digest; an index pointing at another entry's data is refused and recompiled."""
    a, b = _cache_file(tmp_path), _cache_file(tmp_path)
    stale_index = a._load_index()  # both "processes" read the index before either writes
    a._load_index = b._load_index = lambda: dict(stale_index)
    a.save(("sig-a", "target", ("code", "deploy")), {"code": "A"})
    b.save(("sig-b", "target", ("code", "retrieve")), {"code": "B"})
    fresh = _cache_file(tmp_path)
    assert fresh.load(("sig-b", "target", ("code", "retrieve"))) == {"code": "B"}
    # The index kept only the last writer's entry: the other is a miss (a compilation), not
    # the other's code.
    assert fresh.load(("sig-a", "target", ("code", "deploy"))) is None
    assert len(list(tmp_path.glob("f-1.py311.*.nbc"))) == 2
    # An index entry whose data file holds another key's code is refused.
    index = fresh._load_index()
    index[("sig-c", "target", ("code", "station"))] = index[
        ("sig-b", "target", ("code", "retrieve"))
    ]
    fresh._save_index(index)
    with pytest.warns(_numba_cache.CacheWarning, match="another entry"):
        assert _cache_file(tmp_path).load(("sig-c", "target", ("code", "station"))) is None


def test_each_task_compiles_its_step_under_its_own_name():
    """The tasks' kernels are closures of one function: each gets a name of its own (with the
    task's fingerprint), so their compiled symbols and cache files never coincide."""
    from tether_gym.tasks import get_task

    names = {}
    for task in ("deploy", "retrieve", "station"):
        k = get_task(task).kernels
        for f in (k.reset_rows, k.update, k.step_serial, k.step_parallel):
            assert k.fingerprint[:16] in f.py_func.__qualname__, f.py_func.__qualname__
            names.setdefault(f.py_func.__qualname__, set()).add(task)
    assert all(len(tasks) == 1 for tasks in names.values()), names


def test_the_stamped_files_are_derived_from_the_source():
    """Every package module that defines a compiled function, and every package module those
    import (their constants are compiled in), is in the cache's stamp: none kept by hand."""
    import ast
    import os

    root = Path(_numba_cache._ROOT)
    files = set(_numba_cache.KERNEL_FILES)
    for path in root.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        if any(line.startswith("@njit") for line in text.splitlines()):
            assert str(path) in files, path
            for node in ast.walk(ast.parse(text)):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                    "tether_gym."
                ):
                    target = root.joinpath(*node.module.split(".")[1:])
                    mod = target.with_suffix(".py")
                    init = target / "__init__.py"
                    assert str(mod) in files or str(init) in files, (path, node.module)
    kernels = ("equations.py", "advance.py", "diagnostics.py", "integrate/ros34pw2.py")
    for name in ("atmosphere.py", "balloon.py", "layout.py", "winch.py", *kernels):
        assert os.path.join(str(root), "physics", name) in files, name


def test_a_compiled_function_from_a_notebook_cell_compiles_without_a_cache():
    """``cache=True`` on a function with no source file (a notebook cell, ``python -c``)
    compiled in the process instead of failing to stamp '<string>' (the README's task snippet
    failed so)."""
    code = textwrap.dedent(
        """
        from tether_gym.physics.kernels import njit

        @njit(cache=True)
        def twice(x):
            return 2.0 * x

        assert twice(2.0) == 4.0
        print("ok")
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=300
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]


def test_a_slow_first_call_says_it_is_compiling(capsys):
    import time

    with _numba_cache.compile_notice("the test kernels", "a moment", after_s=0.05):
        time.sleep(0.5)
    assert "tether_gym: compiling the test kernels (first use" in capsys.readouterr().err
    with _numba_cache.compile_notice("the test kernels", "a moment", after_s=0.05):
        time.sleep(0.5)  # once per process
    with _numba_cache.compile_notice("other kernels", "a moment", after_s=5.0):
        pass  # a cached call: over before the notice is due
    assert capsys.readouterr().err == ""


@pytest.mark.slow  # compiles every kernel in a fresh cache: a minute or two
def test_the_first_deploy_step_on_an_empty_cache_says_so(tmp_path):
    """On an empty cache the first reset prints the compile notice (it takes tens of
    seconds); the same process's later episodes print nothing more."""
    code = textwrap.dedent(
        """
        import gymnasium as gym, tether_gym
        env = gym.make("tether_gym/Retrieve-v2")
        for seed in (0, 1):
            env.reset(seed=seed)
            env.step(env.action_space.sample())
        """
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, env=env, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    notices = [line for line in proc.stderr.splitlines() if "tether_gym: compiling" in line]
    assert 1 <= len(notices) <= 2 and "Retrieve-v2" in notices[0], proc.stderr[-2000:]
