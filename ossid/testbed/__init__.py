"""The testbed as a library, for users' own end-to-end tests: a small simulated stream in
memory (:func:`make_stream`: frames apart from their ground truth), one variant of the online
loop run on it (:func:`run_variant`) and its metrics. The pytest plugin
(:mod:`ossid.pytest_plugin`, entry point ``ossid``) gives tests the ``ossid_stream`` and
``ossid_stream_factory`` fixtures."""

from ossid.testbed.run import DEFAULT_ADAPT, TINY_ADAPT, VariantResult, run_variant, variant_config
from ossid.testbed.stream import (
    DEFAULT_CONFIG,
    TINY,
    Frame,
    GroundTruth,
    Instance,
    SimStream,
    make_stream,
    read_stream,
    stream_config,
)

__all__ = [
    "DEFAULT_ADAPT",
    "DEFAULT_CONFIG",
    "TINY",
    "TINY_ADAPT",
    "Frame",
    "GroundTruth",
    "Instance",
    "SimStream",
    "VariantResult",
    "make_stream",
    "read_stream",
    "run_variant",
    "stream_config",
    "variant_config",
]
