"""The pytest plugin of ossid-sim (entry point ``ossid``, loaded by pytest wherever the
package is installed): fixtures for end-to-end tests on simulated streams.

- ``ossid_stream``: a tiny deterministic stream (1 scene x 3 frames, 128 x 96, 3 of the novel
  YCB-Video objects and a distractor, seed 0; :func:`ossid.testbed.make_stream`'s defaults),
  made once per test session in seconds. Treat it as read-only: it is shared.
- ``ossid_stream_factory``: ``make(config=None, seed=0, scenes=1, frames=3, overrides=None)``
  -> :class:`ossid.testbed.SimStream`, cached per session by its arguments.

The plugin imports the library only when a test asks for a fixture, so it costs other test
sessions nothing.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def ossid_stream_factory(tmp_path_factory):
    from ossid.testbed import make_stream  # lazily: this module loads in every pytest run

    made: dict = {}

    def make(config=None, seed: int = 0, scenes: int = 1, frames: int = 3, overrides=None):
        key = (str(config), seed, scenes, frames, None if overrides is None else tuple(overrides))
        if key not in made:
            root = tmp_path_factory.mktemp("ossid_stream")
            made[key] = make_stream(config, seed, scenes, frames, overrides, root=root)
        return made[key]

    return make


@pytest.fixture(scope="session")
def ossid_stream(ossid_stream_factory):
    return ossid_stream_factory()
