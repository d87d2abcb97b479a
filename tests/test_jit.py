"""The kernel machinery: declared types, one compilation, strict calls."""

import io

import numpy as np
import pytest

from drake_ballbot import jit


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8)
def _scaled_product(A, x, s):
    return s * (A @ x)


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
