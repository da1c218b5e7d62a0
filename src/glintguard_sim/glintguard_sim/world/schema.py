"""The mission file's JSON Schema (``mission.schema.json`` beside this file), checked on every load."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import jsonschema

SCHEMA_PATH = Path(__file__).with_name("mission.schema.json")


class MissionError(ValueError):
    """Bad mission input: the message is one line that names the file and what is wrong."""


@cache
def _validator() -> jsonschema.protocols.Validator:
    schema = json.loads(SCHEMA_PATH.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def validated(path: str | Path) -> dict:
    """The mission document at ``path``; a MissionError of one line naming the file and the first fault."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise MissionError(f"{path}: not a readable mission file ({err})") from err
    error = jsonschema.exceptions.best_match(_validator().iter_errors(doc))
    if error is not None:
        where = "/".join(map(str, error.absolute_path)) or "the document"
        raise MissionError(f"{path}: {where}: {error.message[:200]}")
    return doc
