"""Reproducible sensor noise indexed by sample number.

A sample's noise is a pure function of (seed, stream, sample index): the
sensors hold no random state, so the same scenario and seed give the same
run whatever order Drake evaluates the ports in, and a test can ask for any
sample directly.  Noise is drawn in blocks of BLOCK samples (drawing a
Generator per sample costs ~100 us; a block costs the same once).
"""

import numpy as np

from drake_ballbot.core.seeds import stream_seed
from drake_ballbot.core.ticks import SAMPLE_LEAD

BLOCK = 1024


class IndexedNoise:
    """Standard normal (or uniform [0, 1)) vectors of size n, one per sample
    index, reproducible from the seed."""

    def __init__(self, seed, name, n, kind="normal"):
        self._seed = stream_seed(seed, name)
        self._n = n
        self._kind = kind
        self._block_index = None
        self._block = None

    def sample(self, k):
        """The vector of sample k (k >= 0)."""
        block, offset = divmod(int(k), BLOCK)
        if block != self._block_index:
            rng = np.random.default_rng(self._seed + [block])
            shape = (BLOCK, self._n)
            self._block = (rng.standard_normal(shape)
                           if self._kind == "normal" else rng.random(shape))
            self._block_index = block
        return self._block[offset]


def constant_draw(seed, name, n):
    """A standard normal vector drawn once per run (e.g. a sensor bias)."""
    # Block indices stay below 2^31: this stream is apart from the blocks.
    rng = np.random.default_rng(stream_seed(seed, name) + [2**31])
    return rng.standard_normal(n)


def sample_index(t, period):
    """The index of the sample taken at (or just before) tick t."""
    return int(np.floor((t + SAMPLE_LEAD) / period + 1e-6))
