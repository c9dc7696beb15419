"""``Config``: a configuration as the command line takes it (files, then ``key.path=VALUE``
sets), resolved and checked by the library: the same TOML keys as ``--print-config``."""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping, Optional

from . import _core


def _literal(value: Any) -> str:
    """A Python value as a TOML value (what ``--set KEY=VALUE`` takes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    raise ValueError(f"a configuration value is a bool, number, string or list, not {value!r}")


class Config:
    """A resolved configuration of an environment (``Config.env``), a session (``simple
    execute``: ``Config.session``) or a study (``Config.study``). Unknown keys and values of the
    wrong type raise ``ValueError`` naming the key and the nearest valid one."""

    def __init__(self, kind: str, name: str, files: Iterable[Any] = (), sets: Optional[Mapping[str, Any]] = None, quick: bool = False):
        self.kind, self.name, self.quick = kind, name, quick
        self.files = [os.fspath(f) for f in files]
        given = dict(sets or {})
        self.sets = [f"{k}={_literal(v)}" for k, v in given.items()]
        # Checked now, so that a mistake shows where it was made.
        self._toml = _core.config_toml(kind, name, self.files, self.sets, quick)

    @classmethod
    def env(cls, task: str = "CrateSync-v0", files: Iterable[Any] = (), **sets: Any) -> "Config":
        """An environment's configuration; keys as ``policy__lambda_pose_m=0.04`` (``__`` for
        the dot) or through ``Config.with_sets``."""
        return cls("env", task, files, {k.replace("__", "."): v for k, v in sets.items()})

    @classmethod
    def session(cls, files: Iterable[Any] = (), **sets: Any) -> "Config":
        """``simple execute``'s configuration: ``policy``, ``controller``, ``execution``."""
        return cls("session", "", files, {k.replace("__", "."): v for k, v in sets.items()})

    @classmethod
    def study(cls, name: str, files: Iterable[Any] = (), quick: bool = False, **sets: Any) -> "Config":
        """A study's configuration, as ``simple run NAME --print-config``."""
        return cls("study", name, files, {k.replace("__", "."): v for k, v in sets.items()}, quick)

    def with_sets(self, sets: Mapping[str, Any]) -> "Config":
        """This configuration with more dotted keys set (later wins)."""
        c = Config.__new__(Config)
        c.kind, c.name, c.quick, c.files = self.kind, self.name, self.quick, list(self.files)
        c.sets = list(self.sets) + [f"{k}={_literal(v)}" for k, v in sets.items()]
        c._toml = _core.config_toml(c.kind, c.name, c.files, c.sets, c.quick)
        return c

    def toml(self) -> str:
        """The resolved configuration: every key with its value."""
        return self._toml

    def to_dict(self) -> dict:
        """The resolved configuration as nested dicts."""
        try:
            import tomllib
        except ModuleNotFoundError:  # Python 3.10
            import tomli as tomllib  # type: ignore
        return tomllib.loads(self._toml)

    def __getitem__(self, dotted: str) -> Any:
        node: Any = self.to_dict()
        for part in dotted.split("."):
            node = node[part]
        return node

    def __repr__(self) -> str:
        return f"Config({self.kind!r}, {self.name!r}, sets={self.sets!r})"
