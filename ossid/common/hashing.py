"""Short content hashes: settings keys and weight digests that a resume can trust."""

from __future__ import annotations

import hashlib
import json


def settings_key(*parts) -> str:
    """A short hash of JSON-able settings (estimator config, scorer file hash, data path)."""
    return hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


def model_digest(model) -> str:
    """A hash of a module's weights (not of its file: calibration rewrites the file's meta)."""
    h = hashlib.sha256()
    for name, tensor in sorted(model.state_dict().items()):
        h.update(name.encode())
        h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()
