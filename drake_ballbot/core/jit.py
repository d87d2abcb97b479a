"""Compiled numerics: the `kernel` decorator and the one-time compilation.

A kernel is a plain Python function in numpy style that fuses one stage of a
control tick (a WBIC tick's projections, a foothold plan, the MPC's
condensed prediction) into one call; numba compiles it.  A call into a
compiled function costs about as much as one numpy call, so kernels pay off
by fusing many small operations, not by compiling them one by one.

Each kernel declares its argument types (the aliases below), and
`compile_kernels()` compiles every kernel of the package for exactly those
types before a simulation starts: on a fresh machine that takes a while and
says so on one line; afterwards numba's on-disk cache (`cache=True`) loads
them in a fraction of a second, in every process, sweep workers included.
The cache is kept in `__pycache__` beside each kernel module when that is
writable and in the user's cache folder (~/.cache/drake_ballbot/numba, or
under XDG_CACHE_HOME) otherwise; `NUMBA_CACHE_DIR` moves it anywhere.

numba checks a cached kernel against its own source file only, while the
compiled code holds copies of the kernels it calls and the constants it
read from other modules: after a change there, the cache would still run
the old code.  So each kernel module's cache lives in a folder named after
a digest of its module and of every package module it imports, through
kernel modules recursively (`source_stamp`, `cache_dir`): a change to any
of them points numba at a new, empty folder, and it compiles again.  The
folder is given to numba through `numba.config.CACHE_DIR` (the module
form of NUMBA_CACHE_DIR, which numba reads as it sets up a function's
cache) while each kernel is declared; no attribute of numba's objects is
written.  In the package's own `__pycache__` folders the stale stamps'
folders are removed once the current ones are compiled (`prune_caches`);
under NUMBA_CACHE_DIR, which other checkouts may share, they are kept.

Debugging: `NUMBA_DISABLE_JIT=1` runs every kernel as the plain Python
function it is (breakpoints, coverage, tracebacks into the kernel), slower.
"""

import ast
import contextlib
import functools
import glob
import hashlib
import importlib
import importlib.util
import os
import pkgutil
import shutil
import sys
import tempfile
import time

import numba
from numba import types

# Argument types.  After compile_kernels() a kernel compiles nothing more: a
# call converts its arguments to the declared types where that is safe (an
# int to a float, a C-contiguous array to any layout) and raises TypeError
# otherwise (a readonly array, an int array for a float one, a strided
# array for a contiguous one).  Any layout ('A') takes slices and
# transposes as they are; C-contiguous ('C') is faster for matrix products.
F8 = types.float64
I8 = types.int64
B1 = types.boolean
F8_1D = types.float64[:]
F8_2D = types.float64[:, :]
F8_3D = types.float64[:, :, :]
F8_1C = types.float64[::1]
F8_2C = types.float64[:, ::1]
F8_3C = types.float64[:, :, ::1]
I8_1D = types.int64[:]
B1_1D = types.boolean[:]

# Kernels live beside the system that uses them, in a module whose name ends
# in "_kernels" (control/wbic/wbic_kernels.py beside control/wbic/wbic.py);
# compile_kernels() imports every such module of the package.
KERNEL_SUFFIX = "_kernels"

_KERNELS = []  # (dispatcher, argument types), in declaration order
_compiled = set()  # id() of the dispatchers compiled

JIT_DISABLED = bool(numba.config.DISABLE_JIT)
# NUMBA_CACHE_DIR as numba read it at import (the kernels' folders go
# below it); kernel() changes numba.config.CACHE_DIR only while it declares.
USER_CACHE_DIR = numba.config.CACHE_DIR
CACHE_PREFIX = "numba-"   # a kernel module's folder: numba-<module>-<stamp>
STAMP_LENGTH = 16         # hex digits of the stamp in the folder's name


def kernel(*argument_types):
    """Declares a kernel compiled for `argument_types` (numba types), cached
    on disk in `cache_dir` of its module.  Returns numba's dispatcher (the
    plain function when NUMBA_DISABLE_JIT=1)."""
    def wrap(function):
        if JIT_DISABLED:
            return numba.njit(cache=True)(function)
        # numba picks the cache's folder as it sets the cache up, here.
        with _numba_cache_dir(cache_dir(function.__module__)):
            dispatcher = numba.njit(cache=True)(function)
        _KERNELS.append((dispatcher, tuple(argument_types)))
        return dispatcher
    return wrap


@contextlib.contextmanager
def _numba_cache_dir(path):
    """numba.config.CACHE_DIR set to `path` for the duration (numba's
    config module takes direct changes; its reload from the environment
    keeps them unless a NUMBA_ variable changed)."""
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = path
    try:
        yield
    finally:
        numba.config.CACHE_DIR = before


def cache_dir(module_name):
    """The folder of a kernel module's cache: numba-<module>-<stamp> (the
    stamp: source_stamp's first STAMP_LENGTH hex digits) in cache_base;
    numba adds a subfolder named after the module's folder."""
    leaf = module_name.rsplit(".", 1)[-1]
    stamp = source_stamp(module_name)[:STAMP_LENGTH]
    return os.path.join(cache_base(module_name),
                        f"{CACHE_PREFIX}{leaf}-{stamp}")


def cache_base(module_name):
    """Where a kernel module's cache folders go: under NUMBA_CACHE_DIR when
    set, else the `__pycache__` beside the module when it can be written,
    else the user's cache folder."""
    if USER_CACHE_DIR:
        return os.path.join(USER_CACHE_DIR, "drake_ballbot")
    beside = os.path.join(os.path.dirname(_origin(module_name)),
                          "__pycache__")
    if _writable(beside):
        return beside
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(
        os.path.expanduser("~"), ".cache")
    return os.path.join(home, "drake_ballbot", "numba")


def _writable(folder):
    """Whether `folder` exists or can be made, and takes a file."""
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _in_tree(module_name):
    """Whether the module's cache is in its own `__pycache__` (the
    package's, so that its stale folders may go)."""
    return cache_base(module_name) == os.path.join(
        os.path.dirname(_origin(module_name)), "__pycache__")


def _package_imports(module_name):
    """The package modules (drake_ballbot.*, not this one) that the source
    of `module_name` imports, at any depth of its code."""
    tree = ast.parse(_source(module_name).decode())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and (
                node.level == 0):
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}"
                         for alias in node.names)
    return sorted(name for name in names
                  if name.startswith("drake_ballbot.") and name != __name__
                  and _is_module(name))


def _is_module(name):
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _origin(module_name):
    """The source file of a module (found, not imported)."""
    return importlib.util.find_spec(module_name).origin


def _source(module_name):
    with open(_origin(module_name), "rb") as f:
        return f.read()


def source_dependencies(module_name):
    """`module_name` and the package modules its compiled code may hold
    copies of: those it imports, and theirs when they are kernel modules."""
    found, todo = [], [module_name]
    while todo:
        name = todo.pop()
        if name in found:
            continue
        found.append(name)
        if name == module_name or name.endswith(KERNEL_SUFFIX):
            todo.extend(_package_imports(name))
    return sorted(found)


@functools.lru_cache(maxsize=None)
def source_stamp(module_name):
    """The cache stamp of a kernel module's kernels: a digest of the source
    of source_dependencies(module_name)."""
    digest = hashlib.sha256()
    for name in source_dependencies(module_name):
        digest.update(name.encode() + b"\0" + _source(name) + b"\0")
    return digest.hexdigest()


def kernel_modules():
    """Names of the package's kernel modules."""
    package = importlib.import_module("drake_ballbot")
    return sorted(
        info.name for info in pkgutil.walk_packages(package.__path__,
                                                    "drake_ballbot.")
        if info.name.endswith(KERNEL_SUFFIX))


def kernels():
    """[(dispatcher, argument types)] of every kernel declared so far."""
    return list(_KERNELS)


def _is_cached(dispatcher):
    """Whether the kernel's cache folder holds a cache index (numba's
    public `stats.cache_path`; one per kernel module and stamp, so an
    index there is this code's, and a kernel compiled there before)."""
    return bool(glob.glob(os.path.join(dispatcher.stats.cache_path,
                                       "*.nbi")))


def cache_folder():
    """Where numba caches the kernels (the first kernel's folder)."""
    if not _KERNELS:
        return None
    return _KERNELS[0][0].stats.cache_path


def prune_caches():
    """Removes the cache folders of stale stamps beside the current ones,
    in the package's own `__pycache__` folders only (a NUMBA_CACHE_DIR may
    be shared with other checkouts).  Returns the folders removed."""
    current = {}
    for dispatcher, _ in _KERNELS:
        module = dispatcher.py_func.__module__
        if _in_tree(module):
            current[module] = cache_dir(module)
    removed = []
    for module, keep in current.items():
        leaf = module.rsplit(".", 1)[-1]
        pattern = os.path.join(os.path.dirname(keep),
                               f"{CACHE_PREFIX}{leaf}-*")
        for folder in glob.glob(pattern):
            if folder != keep and os.path.isdir(folder):
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder)
        # numba's own files from before the stamped folders.
        for path in glob.glob(os.path.join(os.path.dirname(keep),
                                           f"{leaf}.*.nb[ci]")):
            with contextlib.suppress(OSError):
                os.remove(path)
                removed.append(path)
    return removed


def compile_kernels(stream=None):
    """Compiles (or loads from the cache) every kernel of the package not yet
    compiled, for its declared types; a no-op under NUMBA_DISABLE_JIT.
    When something must be compiled, says so on one line of `stream`
    (stderr by default) with the time it took.  Returns the seconds spent
    compiling (0 when everything came from the cache)."""
    if JIT_DISABLED:
        return 0.0
    for module in kernel_modules():
        importlib.import_module(module)
    pending = [(d, a) for d, a in _KERNELS if id(d) not in _compiled]
    if not pending:
        return 0.0
    stream = sys.stderr if stream is None else stream
    missing = [d for d, _ in pending if not _is_cached(d)]
    start = time.perf_counter()
    if missing:
        print(f"numba: compiling {len(missing)} of {len(_KERNELS)} kernels "
              f"once (cache: {cache_folder()}) ...", end="", file=stream,
              flush=True)
    compiled = 0
    for dispatcher, argument_types in pending:
        misses = sum(dispatcher.stats.cache_misses.values())
        dispatcher.compile(argument_types)
        # From now on a call with other types is an error, never a silent
        # compilation in the middle of a control tick.
        dispatcher.disable_compile()
        _compiled.add(id(dispatcher))
        compiled += sum(dispatcher.stats.cache_misses.values()) > misses
    seconds = time.perf_counter() - start
    if compiled:
        prune_caches()
    if missing:
        print(f" done in {seconds:.1f} s", file=stream, flush=True)
    elif compiled:
        print(f"numba: recompiled {compiled} changed kernels in "
              f"{seconds:.1f} s (cache: {cache_folder()})", file=stream,
              flush=True)
    return seconds if compiled else 0.0
