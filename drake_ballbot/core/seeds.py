"""A run's random streams: each named stream (a sensor's noise, a fault, a
sweep's draw) gets its own seed from the run's, so that adding one stream
changes no other."""

import zlib


def stream_seed(seed, name):
    """A seed for the named stream (a sensor, a fault) of a run's seed."""
    return [int(seed) & 0xFFFFFFFF, zlib.crc32(name.encode())]
