"""The learned model's file: versioned JSON, written atomically, every field checked on load.

The format lives here rather than on ``LearnedModel``, so that the core (symbols, rules,
the model) reads and writes nothing: the ground floor does not reach up to the files. A
model file names its kind and version (``"format": "ltl2pddl.model"``), so that another
file, or a model of a newer version, is refused by name rather than misread.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.codec import (
    rule_from_json,
    rule_to_json,
    signature_from_json,
    signature_to_json,
)
from ltl2pddl.io.files import FileFormatError, read_json, write_json
from ltl2pddl.io.validate import as_list, as_metadata, as_object, required, sub

# The format tag names the kind of file, not the module that writes it: it stays when
# code moves. Version 2 renamed the list of rules from "operators" to "rules"; version 1
# files are still read.
MODEL_FORMAT = "ltl2pddl.model"
MODEL_SCHEMA_VERSION = 2
_OLDER_SCHEMAS = (1,)

__all__ = ["MODEL_FORMAT", "MODEL_SCHEMA_VERSION", "load_model", "model_from_json",
           "model_to_json", "save_model"]


def model_to_json(model: LearnedModel) -> dict[str, Any]:
    """The model's JSON body (signature, rules, metadata)."""
    return {
        "signature": signature_to_json(model.signature),
        "rules": [rule_to_json(r) for r in model.rules],
        "metadata": model.metadata,
    }


def save_model(model: LearnedModel, path: str | os.PathLike[str], *,
               overwrite: bool = False) -> Path:
    """Write ``model`` to ``path`` atomically; an existing file is kept unless
    ``overwrite`` (``RefusingToOverwrite``). Returns the path."""
    return write_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION, model_to_json(model),
                      overwrite=overwrite)


def model_from_json(data: dict[str, Any]) -> LearnedModel:
    """A model from its JSON body; every field is checked, and a bad one is named by its
    path (``rules[0].precondition[2].positive: expected a boolean ...``)."""
    return _from_document(data, "rules")


def load_model(path: str | os.PathLike[str]) -> LearnedModel:
    """The model saved at ``path``; a corrupt, foreign or newer file is refused by name."""
    document = read_json(path, MODEL_FORMAT, MODEL_SCHEMA_VERSION, older=_OLDER_SCHEMAS)
    # version 1 called the rules "operators"; errors name the key the file has
    key = "operators" if document["schema_version"] == 1 and "operators" in document else (
        "rules"
    )
    try:
        return _from_document(document, key)
    except FileFormatError as error:
        raise FileFormatError(f"{path}: {error}") from None


def _from_document(data: Any, rules_key: str) -> LearnedModel:
    body = as_object(data, "model")
    signature = signature_from_json(required(body, "signature", ""), "signature")
    entries = as_list(required(body, rules_key, ""), rules_key)
    rules = tuple(rule_from_json(r, signature, sub(rules_key, i))
                  for i, r in enumerate(entries))
    first: dict[str, int] = {}
    for i, rule in enumerate(rules):
        if rule.name in first:
            raise FileFormatError(
                f"{sub(sub(rules_key, i), 'name')}: duplicate rule name {rule.name!r} "
                f"(also {sub(rules_key, first[rule.name])}); each rule is one PDDL action"
            )
        first[rule.name] = i
    metadata = as_metadata(body.get("metadata", {}), "metadata")
    return LearnedModel(signature=signature, rules=rules, metadata=metadata)
