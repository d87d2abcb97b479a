"""The kernel machinery: declared types, one compilation, strict calls."""

import io

import numpy as np
import pytest

from drake_ballbot.core import jit


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8)
def _scaled_product(A, x, s):
    y = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            y[i] += s * A[i, k] * x[k]
    return y


def test_a_kernel_is_compiled_once_for_its_declared_types():
    jit.compile_kernels(stream=io.StringIO())
    A, x = np.arange(9.0).reshape(3, 3), np.ones(3)
    # C-contiguous arrays and an int scalar convert to the declared types.
    np.testing.assert_allclose(_scaled_product(A, x, 2), 2 * A @ x)
    np.testing.assert_allclose(_scaled_product(A.T, x, 1.0), A.T @ x)
    if not jit.JIT_DISABLED:
        assert len(_scaled_product.signatures) == 1


@pytest.mark.skipif(jit.JIT_DISABLED, reason="plain Python takes anything")
def test_a_call_with_other_types_fails_instead_of_compiling():
    jit.compile_kernels(stream=io.StringIO())
    readonly = np.ones(3)
    readonly.flags.writeable = False
    with pytest.raises(TypeError):
        _scaled_product(np.eye(3), readonly, 1.0)
    with pytest.raises(TypeError):
        _scaled_product(np.eye(3), np.ones(3, dtype=np.int64), 1.0)


def test_every_kernel_module_is_found():
    names = jit.kernel_modules()
    assert all(name.startswith("drake_ballbot.") for name in names)
    assert all(name.endswith("_kernels") for name in names)


def test_a_kernel_cache_is_stamped_with_the_kernels_it_calls():
    """numba checks a cache against the kernel's own file only: the stamp
    also covers the stage modules wbic_tick calls and the modules whose
    constants they read, so a change there compiles it again."""
    tick = "drake_ballbot.control.wbic.wbic_kernels"
    assert set(jit.source_dependencies(tick)) >= {
        tick, "drake_ballbot.control.wbic.wbic_kinematics_kernels",
        "drake_ballbot.control.wbic.wbic_task_kernels",
        "drake_ballbot.control.wbic.wbic_priority_kernels",
        "drake_ballbot.control.wbic.wbic_qp_kernels"}
    assert "drake_ballbot.core.robot" in jit.source_dependencies(
        "drake_ballbot.control.feet.footstep_kernels")


def test_the_stamp_changes_with_a_dependency(monkeypatch):
    module = "drake_ballbot.control.feet.footstep_kernels"
    before = jit.source_stamp(module)
    original = jit._source

    def edited(name):
        text = original(name)
        return text + b"# edited" if name.endswith("feet_kernels") else text

    monkeypatch.setattr(jit, "_source", edited)
    jit.source_stamp.cache_clear()
    try:
        assert jit.source_stamp(module) != before
    finally:
        monkeypatch.undo()
        jit.source_stamp.cache_clear()
    assert jit.source_stamp(module) == before


@pytest.mark.skipif(jit.JIT_DISABLED, reason="no cache without the JIT")
def test_a_kernel_caches_in_its_stamped_folder():
    """The cache folder is named after the stamp (numba reads it from
    numba.config.CACHE_DIR), so a changed dependency means a new folder."""
    folder = jit.cache_dir(__name__)
    assert _scaled_product.stats.cache_path.startswith(folder + "/")
    assert jit.source_stamp(__name__)[:jit.STAMP_LENGTH] in folder
    # numba's setting is back to what the environment said.
    import numba
    assert numba.config.CACHE_DIR == jit.USER_CACHE_DIR


@pytest.mark.skipif(jit.JIT_DISABLED, reason="no cache without the JIT")
def test_stale_cache_folders_are_pruned():
    jit.compile_kernels(stream=io.StringIO())
    keep = jit.cache_dir(__name__)
    if not jit._in_tree(__name__):
        pytest.skip("the cache is not in the tests' own __pycache__")
    stale = keep.rsplit("-", 1)[0] + "-" + "0" * jit.STAMP_LENGTH
    import os
    os.makedirs(os.path.join(stale, "sub"), exist_ok=True)
    assert stale in jit.prune_caches()
    assert not os.path.exists(stale) and os.path.isdir(keep)


def test_jit_writes_no_private_attribute_of_numba():
    """jit.py reads and writes only numba's public names (numba.config,
    dispatcher.stats, compile, disable_compile, py_func)."""
    import ast
    import inspect
    tree = ast.parse(inspect.getsource(jit))
    private = sorted({node.attr for node in ast.walk(tree)
                      if isinstance(node, ast.Attribute)
                      and node.attr.startswith("_")
                      and not node.attr.startswith("__")})
    assert private == [], private
