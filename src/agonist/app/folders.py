"""An experiment's output folder: stamped with the configuration whose results it holds, so that
a run does not mix its files with another configuration's."""

from __future__ import annotations

import json
from hashlib import sha256
from pathlib import Path

from agonist.app.config import flatten
from agonist.app.outputs import finite_json, write_text

#: The file in an output folder naming the configuration whose results it holds.
STAMP = ".agonist-config.json"


def configuration_hash(identity: dict) -> str:
    """The SHA-256 of a configuration (``{"experiment": ..., "config": ...}``) as JSON with
    sorted keys: the same configuration always gives the same hash."""
    cleaned, _ = finite_json(identity)
    text = json.dumps(cleaned, sort_keys=True, separators=(",", ":"), default=str)
    return sha256(text.encode()).hexdigest()


def claim_folder(path, identity: dict, force: bool = False) -> Path:
    """Makes ``path`` the output folder of the configuration ``identity`` and stamps it
    (``.agonist-config.json``). A folder that is empty, or already holds this configuration's
    results (a rerun), is accepted; one holding anything else is refused with a ValueError
    naming the fields that differ, unless ``force``. An unwritable folder is a ValueError."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"output folder '{path}' is a file")
    digest = configuration_hash(identity)
    stamp = path / STAMP
    if path.is_dir() and any(path.iterdir()) and not force:
        try:
            stored = json.loads(stamp.read_text())
        except (OSError, json.JSONDecodeError):
            raise ValueError(f"output folder '{path}' is not empty and holds no agonist configuration stamp; "
                             f"choose another --out or pass --force to write into it") from None
        if stored.get("hash") != digest:
            ours, theirs = flatten(finite_json(identity)[0]), flatten(stored.get("identity", {}))
            differing = sorted(key for key in ours.keys() | theirs.keys() if ours.get(key) != theirs.get(key))
            shown = ", ".join(differing[:5]) + (", ..." if len(differing) > 5 else "")
            raise ValueError(f"output folder '{path}' holds results of another configuration (differing: {shown}); "
                             f"choose another --out or pass --force to write into it")
    try:
        path.mkdir(parents=True, exist_ok=True)
        write_text(stamp, json.dumps({"hash": digest, "identity": finite_json(identity)[0]}, indent=1,
                                     default=str) + "\n")
    except OSError as error:
        raise ValueError(f"output folder '{path}' is not writable: {error.strerror}") from None
    return path
