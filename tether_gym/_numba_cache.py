"""Numba's on-disk cache for the package's kernels: stamped with every kernel file, and never
an error.

:func:`njit` is ``numba.njit`` except that ``cache=True`` gives the function a
:class:`KernelCache` instead of numba's own cache. That cache differs in three ways.

* Its stamp hashes all the kernel files together (and the function's own file). Numba keys a
  cached function on its own source file only, so a compiled function that calls kernels from
  another file (the environments' fused step calls the physics step) would keep stale machine
  code after that other file changes (constants imported from other modules are compiled in
  too).
* Where it is kept: numba's usual places in numba's order (``NUMBA_CACHE_DIR``, the package's
  ``__pycache__``, the user cache directory ``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``),
  then a private directory in the temporary directory. With none writable (a read-only
  install and no writable home) the kernels are compiled in every process, with a
  :class:`CacheWarning`; numba itself raises ``RuntimeError: cannot cache function ...: no
  locator available`` there.
* An unreadable entry (a truncated or garbage index or data file, or one that fails to load) is
  a cache miss with a :class:`CacheWarning`: the kernel is compiled and the entry rewritten.
  Data files carry a checksum, so a damaged one is never handed to the loader. A failure to
  save is a warning too.

This leans on ``numba.core.caching``'s internals (written against numba 0.68; older releases
spell some of the names with a leading underscore): with any other layout numba's own cache is
used. ``NUMBA_CACHE_LOCATOR_CLASSES`` still overrides the locators.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import stat
import sys
import tempfile
import threading
import warnings
import zlib

_ROOT = os.path.dirname(os.path.abspath(__file__))


def _kernel_files() -> tuple[str, ...]:
    """The files whose code or constants the compiled kernels contain, derived from the source:
    every module of the package that defines a compiled function (a line starting with
    ``@njit``), and every package module those import, transitively (their constants, the
    packed rows' columns, the atmosphere's layers, helium's gas constant..., are compiled in).
    Read as text (``ast``), never imported, so a new kernel module or a new import can never be
    forgotten from the cache's stamp."""
    import ast

    def path_of(module: str) -> str | None:
        parts = module.split(".")
        if parts[0] != "tether_gym":
            return None
        base = os.path.join(_ROOT, *parts[1:])
        for cand in (base + ".py", os.path.join(base, "__init__.py")):
            if os.path.isfile(cand):
                return cand
        return None

    def imports(path: str) -> set[str]:
        rel = os.path.relpath(path, _ROOT)[:-3].replace(os.sep, ".")
        package = ("tether_gym." + rel).rsplit(".", 1)[0]
        if rel.endswith("__init__"):
            package = "tether_gym." + rel.removesuffix(".__init__").removesuffix("__init__")
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read(), path)
        names: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    mod = ".".join([*up, mod] if mod else up)
                names.add(mod)
                names.update(f"{mod}.{a.name}" for a in node.names)  # a submodule
        return {p for p in (path_of(n) for n in names) if p is not None}

    seeds = []
    for folder, _dirs, files in os.walk(_ROOT):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(folder, f)
                with open(path, encoding="utf-8") as fh:
                    if any(line.startswith("@njit") for line in fh):
                        seeds.append(path)
    found: set[str] = set()
    todo = list(seeds)
    while todo:
        path = todo.pop()
        if path not in found:
            found.add(path)
            todo.extend(imports(path) - found)
    return tuple(sorted(found))


KERNEL_FILES = _kernel_files()
"""The files whose code or constants the compiled kernels contain (see :func:`_kernel_files`)."""


class CacheWarning(UserWarning):
    """The compiled kernels' on-disk cache could not be used as usual (they are compiled)."""


_warned: set[str] = set()


def _warn(kind: str, message: str) -> None:
    """One warning of each kind per process (a damaged cache would otherwise warn for every
    kernel)."""
    if kind in _warned:
        return
    _warned.add(kind)
    warnings.warn(f"tether_gym: {message}", CacheWarning, stacklevel=2)


_DATA_MAGIC = b"tether_gym numba cache data v3\n"
"""The start of a data file: the format, then the CRC-32 of the pickled entry (4 bytes, big
endian; against damage, not tampering: whoever can write the cache can write a valid entry)."""
_CHECK = 4

_stamps: dict[str | None, bytes] = {}


def _combined_stamp(extra: str | None = None) -> bytes:
    """sha256 of the kernel files (and ``extra``, a function's own file, if not one of them),
    as they were when this process first asked: the stamp is frozen for the process.

    It names the source the process compiles from, so it must not follow later edits: a
    process that imported the kernels and then saw a file change on disk would otherwise save
    machine code of the old source under the new source's stamp, and every later process
    would load that stale code (seen: a test run left a task kernel that computed rewards from
    an older layout). :func:`enable_cache` asks at decoration, i.e. at import.
    """
    paths = KERNEL_FILES
    if extra is not None and os.path.abspath(extra) not in KERNEL_FILES:
        paths = (*KERNEL_FILES, os.path.abspath(extra))
    key = None if len(paths) == len(KERNEL_FILES) else paths[-1]
    if key not in _stamps:
        digest = hashlib.sha256(_DATA_MAGIC)  # entries in an older format are stale, not bad
        for path in paths:
            with open(path, "rb") as fh:
                digest.update(fh.read())
        _stamps[key] = digest.digest()
    return _stamps[key]


def _private_temp_root() -> str:
    """This user's cache directory in the temporary directory, created private (0700). One
    made by someone else, or readable or writable by others, is refused (OSError): cached
    kernels are pickles, loading one runs code."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    name = "tether_gym-numba-cache" + ("" if uid is None else f"-{uid}")
    root = os.path.join(tempfile.gettempdir(), name)
    os.makedirs(root, mode=0o700, exist_ok=True)
    st = os.lstat(root)
    if not stat.S_ISDIR(st.st_mode) or (
        uid is not None and (st.st_uid != uid or st.st_mode & 0o077)
    ):
        raise OSError(f"{root} is not a private directory of this user")
    return root


class _CorruptEntry(Exception):
    pass


def _key_digest(key) -> str:
    """A stable name for a cache entry's key (numba's signature, target and code hashes)."""
    return hashlib.sha256(repr(key).encode()).hexdigest()[:24]


def _crc(data: bytes) -> bytes:
    return zlib.crc32(data).to_bytes(_CHECK, "big")


def _numba_caching():
    """numba's caching classes the cache builds on: (FunctionCache, CompileResultCacheImpl,
    IndexDataCacheFile, _CacheLocator, _SourceFileBackedLocatorMixin, [the locators in
    numba's order]), or None if numba's caching internals are not the expected ones."""
    try:
        from numba.core import caching

        def get(name):  # numba < 0.61 spells several of them with a leading underscore
            found = getattr(caching, name, None) or getattr(caching, f"_{name}", None)
            if found is None:
                raise AttributeError(name)
            return found

        function_cache = get("FunctionCache")
        impl_base = get("CompileResultCacheImpl")
        index_file = get("IndexDataCacheFile")
        locator_base = get("_CacheLocator")
        source_mixin = get("_SourceFileBackedLocatorMixin")
        locators = [
            get(name)
            for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
        ]
    except (ImportError, AttributeError):  # pragma: no cover - another numba layout
        return None
    return function_cache, impl_base, index_file, locator_base, source_mixin, locators


class _Stamped:
    """A locator whose source stamp is :func:`_combined_stamp` (all the kernel files)."""

    _tether_gym = True

    def get_source_stamp(self):
        return _combined_stamp(self._py_file)


def _stamped(base):
    """numba's locator class ``base`` with the package's stamp."""
    return type(f"TetherGym{base.__name__}", (_Stamped, base), {})


def _temp_dir_locator(source_mixin, locator_base):
    """The locator of the last resort: a private directory in the temporary directory."""

    class TetherGymTempDirCacheLocator(_Stamped, source_mixin, locator_base):
        """A private directory in the temporary directory (the last resort)."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._subpath = self.get_suitable_cache_subpath(py_file)
            self._cache_path = os.path.join(tempfile.gettempdir(), self._subpath)

        def get_cache_path(self):
            return self._cache_path

        def ensure_cache_path(self):
            self._cache_path = os.path.join(_private_temp_root(), self._subpath)
            super().ensure_cache_path()

        @classmethod
        def from_function(cls, py_func, py_file):
            self = super().from_function(py_func, py_file)
            if self is not None:
                _warn(
                    "temp",
                    "no writable cache directory for the compiled kernels (NUMBA_CACHE_DIR, "
                    "the package's __pycache__, the user cache directory); caching them in "
                    f"{os.path.dirname(self._cache_path)}",
                )
            return self

    return TetherGymTempDirCacheLocator


def _index_file(index_file):
    """numba's index/data file pair with unreadable entries a warned miss, data files named
    by their key and checksummed."""

    class _IndexDataCacheFile(index_file):
        def _load_index(self):
            try:
                overloads = super()._load_index()
                if not isinstance(overloads, dict):
                    raise _CorruptEntry(f"index holds a {type(overloads).__name__}")
            except Exception as exc:
                _warn(
                    "corrupt",
                    f"unreadable numba cache index {self._index_path} ({exc!r}); compiling "
                    "and rewriting it",
                )
                return {}
            return overloads

        # numba names an entry's data file by the index's size when it is added, so two
        # processes adding different entries to one index at once pick the same file, and the
        # index of one then points at the other's code (a kernel of another signature or
        # another task). Here the file is named by a digest of the entry's key, and the data
        # carries that digest, checked on load.
        def save(self, key, data):
            overloads = self._load_index()
            name = overloads.get(key)
            if name is None:
                name = self._index_name.removesuffix(".nbi") + f".{_key_digest(key)}.nbc"
                overloads[key] = name
                self._save_index(overloads)
            self._save_data(name, (_key_digest(key), data))

        def load(self, key):
            try:
                overloads = self._load_index()
                name = overloads.get(key)
                if name is None:
                    return None
                try:
                    digest, data = self._load_data(name)
                except OSError:  # removed meanwhile: compile
                    return None
                if digest != _key_digest(key):
                    raise _CorruptEntry("the data file holds another entry's code")
                return data
            except Exception as exc:
                _warn(
                    "corrupt",
                    f"unreadable numba cache entry in {self._cache_path} ({exc!r}); compiling "
                    "and rewriting it",
                )
                return None

        def _save_data(self, name, data):
            data = self._dump(data)
            with self._open_for_write(self._data_path(name)) as f:
                f.write(_DATA_MAGIC + _crc(data) + data)

        def _load_data(self, name):
            with open(self._data_path(name), "rb") as f:
                blob = f.read()
            head = len(_DATA_MAGIC) + _CHECK
            body = blob[head:]
            if (
                blob[: len(_DATA_MAGIC)] != _DATA_MAGIC
                or _crc(body) != blob[len(_DATA_MAGIC) : head]
            ):
                raise _CorruptEntry("bad checksum (truncated or overwritten)")
            return pickle.loads(body)

    return _IndexDataCacheFile


def _kernel_cache(function_cache, impl_base, index_file_class, locator_classes):
    """numba's FunctionCache with the package's locators, index file and error handling."""

    class _Impl(impl_base):
        _locator_classes = locator_classes

    class KernelCache(function_cache):
        """numba's FunctionCache with the package's stamp, locators and error handling."""

        _impl_class = _Impl

        def __init__(self, py_func):
            super().__init__(py_func)
            self._cache_file = index_file_class(
                cache_path=self._cache_path,
                filename_base=self._impl.filename_base,
                source_stamp=self._impl.locator.get_source_stamp(),
            )

        def load_overload(self, sig, target_context):
            try:
                return super().load_overload(sig, target_context)
            except Exception as exc:  # e.g. an entry that unpickles but does not rebuild
                _warn(
                    "corrupt",
                    f"could not load a cached kernel from {self._cache_path} ({exc!r}); "
                    "compiling it",
                )
                return None

        def save_overload(self, sig, data):
            try:
                super().save_overload(sig, data)
            except Exception as exc:
                _warn(
                    "save",
                    f"could not save a compiled kernel to {self._cache_path} ({exc!r}); it "
                    "will be compiled again in the next process",
                )

    return KernelCache


def _build():
    """The cache classes (None if numba's caching internals are not the expected ones)."""
    found = _numba_caching()
    if found is None:  # pragma: no cover - another numba layout
        return None
    function_cache, impl_base, index_file, locator_base, source_mixin, locators = found
    locator_classes = [*map(_stamped, locators), _temp_dir_locator(source_mixin, locator_base)]
    return _kernel_cache(function_cache, impl_base, _index_file(index_file), locator_classes)


KernelCache = _build()


_NOTICED: set[str] = set()
_SILENCED = threading.Event()  # set while a caller shows its own progress (the warm-up)


@contextlib.contextmanager
def notices_silenced():
    """Within: no compile notice (for a caller that shows its own progress bar)."""
    _SILENCED.set()
    try:
        yield
    finally:
        _SILENCED.clear()


@contextlib.contextmanager
def compile_notice(what: str, expected: str, after_s: float = 2.0):
    """Around a first call that may compile: if it is still running after ``after_s`` seconds
    (the cache is empty or stale), say once per process on stderr what is compiling and how
    long it takes, so a newcomer's first minute is not a silent one. A cached call ends long
    before and prints nothing."""
    if what in _NOTICED or _SILENCED.is_set():
        yield
        return
    _NOTICED.add(what)

    def say() -> None:
        print(
            f"tether_gym: compiling {what} (first use on this machine or after an update, "
            f"{expected}; cached for later runs; `python -m tether_gym.warmup` compiles "
            "everything up front)",
            file=sys.stderr,
            flush=True,
        )

    timer = threading.Timer(after_s, say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def enable_cache(dispatcher) -> None:
    """Give a numba dispatcher the package's cache (or numba's, or none, with a warning)."""
    if not hasattr(dispatcher, "enable_caching"):  # NUMBA_DISABLE_JIT: a plain function
        return
    if KernelCache is None:  # pragma: no cover - another numba layout
        dispatcher.enable_caching()
        return
    source = dispatcher.py_func.__code__.co_filename
    if not os.path.isfile(source):  # a notebook cell, ``python -c``: no file to stamp or
        return  # to cache beside, so compiled in each process (numba would raise instead)
    _combined_stamp(source)  # frozen now, at import
    try:
        dispatcher._cache = KernelCache(dispatcher.py_func)
    except Exception as exc:  # numba: "cannot cache function ...: no locator available"
        _warn(
            "none",
            f"no writable cache directory for the compiled kernels ({exc}); they are "
            "compiled in every process (set NUMBA_CACHE_DIR to a writable directory)",
        )


def numba_options(kwargs: dict) -> dict:
    """The package's njit options as numba's: ``borrows=True`` (numba's private ``_nrt=False``)
    marks a function that allocates no array and returns none, so numba counts no references
    on its array arguments. It otherwise increfs every array argument on entry and decrefs it
    on exit, each an atomic add (a lock-prefixed instruction): measured, these took ~14 % of
    an environment step, the physics being many small calls on the same few arrays. Such a
    function may slice its arguments (the caller keeps them alive for the call); numba raises
    at compilation if it allocates."""
    options = {key: value for key, value in kwargs.items() if key not in ("cache", "borrows")}
    if kwargs.get("borrows", False):
        options["_nrt"] = False
    return options


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` meaning the package's :class:`KernelCache`, and the
    package's ``borrows`` option (see :func:`numba_options`).

    Explicit signatures (compiled at decoration) go to numba unchanged, with numba's cache.
    """
    import numba

    if (args and not callable(args[0])) or not kwargs.get("cache", False):
        return numba.njit(*args, **numba_options(kwargs))
    options = numba_options(kwargs)

    def wrap(func):
        dispatcher = numba.njit(**options)(func)
        enable_cache(dispatcher)
        return dispatcher

    return wrap(args[0]) if args else wrap
