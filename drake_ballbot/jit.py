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
numba keeps the cache in `__pycache__` beside each module when that is
writable and in the user's cache folder otherwise; `NUMBA_CACHE_DIR` moves
it anywhere.

numba checks a cached kernel against its own source file only, while the
compiled code holds copies of the kernels it calls and the constants it
read from other modules: after a change there, the cache would still run
the old code.  So each kernel's cache is stamped with a digest of its module
and of every package module it imports, through kernel modules
recursively (`source_stamp`): a change to any of them compiles it again.

Debugging: `NUMBA_DISABLE_JIT=1` runs every kernel as the plain Python
function it is (breakpoints, coverage, tracebacks into the kernel), slower.
"""

import ast
import functools
import hashlib
import importlib
import importlib.util
import os
import pkgutil
import sys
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
# in "_kernels" (control/wbic_kernels.py beside control/wbic.py);
# compile_kernels() imports every such module of the package.
KERNEL_SUFFIX = "_kernels"

_KERNELS = []  # (dispatcher, argument types), in declaration order
_compiled = set()  # id() of the dispatchers compiled

JIT_DISABLED = bool(numba.config.DISABLE_JIT)


def kernel(*argument_types):
    """Declares a kernel compiled for `argument_types` (numba types), cached
    on disk.  Returns numba's dispatcher (the plain function when
    NUMBA_DISABLE_JIT=1)."""
    def wrap(function):
        dispatcher = numba.njit(cache=True)(function)
        if not JIT_DISABLED:
            # Read by numba when it first looks at the cache index.
            dispatcher._cache._cache_file._source_stamp = source_stamp(
                function.__module__)
            _KERNELS.append((dispatcher, tuple(argument_types)))
        return dispatcher
    return wrap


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


def _source(module_name):
    with open(importlib.util.find_spec(module_name).origin, "rb") as f:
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
    """Whether numba's cache index for this kernel exists (a stale index,
    after the source changed, still counts: numba recompiles then, and
    compile_kernels reports it afterwards)."""
    return os.path.exists(dispatcher._cache._cache_file._index_path)


def cache_folder():
    """Where numba caches the kernels (the first kernel's folder)."""
    if not _KERNELS:
        return None
    return _KERNELS[0][0]._cache._cache_path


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
    if missing:
        print(f" done in {seconds:.1f} s", file=stream, flush=True)
    elif compiled:
        print(f"numba: recompiled {compiled} changed kernels in "
              f"{seconds:.1f} s (cache: {cache_folder()})", file=stream,
              flush=True)
    return seconds if compiled else 0.0
