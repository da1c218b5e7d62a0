"""The parameter file of the one-process suite (glintguard_suite), without importing ROS.

Every node of the process reads the same ``--params-file``, so each node's section is keyed by its
fully qualified name (``/uav1/ifds_planner``) and holds what the multi-process launch gives that node:
its YAML file, then the launch's overrides in order (later wins).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import yaml

from glintguard_common.params import load_node_params


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """``{"mpc.horizon": 12}`` → ``{"mpc": {"horizon": 12}}`` (rcl's parameter file form)."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        *parents, leaf = name.split(".")
        node = tree
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = list(value) if isinstance(value, tuple) else value
    return tree


def full_name(namespace: str, node: str) -> str:
    ns = namespace.strip("/")
    return f"/{ns}/{node}" if ns else f"/{node}"


def suite_sections(sources: dict[str, list[str | dict[str, Any]]], namespace: str) -> dict[str, Any]:
    """``sources``: node name → its parameter sources in order, a YAML file's path (that node's section of
    it) or a dict of flattened values."""
    sections = {}
    for node, layers in sources.items():
        flat: dict[str, Any] = {}
        for layer in layers:
            flat.update(load_node_params(layer, node) if isinstance(layer, (str, Path)) else layer)
        sections[full_name(namespace, node)] = {"ros__parameters": nest(flat)}
    return sections


def one_process_params(sources: dict[str, list[str | dict[str, Any]]], namespace: str) -> str:
    """Write ``suite_sections`` to a new temporary file (as launch_ros does for its parameter dicts); its path."""
    with tempfile.NamedTemporaryFile("w", prefix="glintguard_suite_", suffix=".yaml", delete=False) as fh:
        yaml.safe_dump(suite_sections(sources, namespace), fh, sort_keys=False)
    return fh.name
