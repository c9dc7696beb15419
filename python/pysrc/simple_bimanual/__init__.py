"""SIMPLe (Safe Interactive Movement Primitives Learning) for dual-arm Pandas, from Python.

A binding over the simple-bimanual Rust library (MuJoCo 2.2.2): nothing here re-implements the
policy, the controller or the judge.

* ``load_demo(path)``: a demonstration (our CSV, the authors' ``.npz``, a run folder).
* ``Config``: a typed configuration, the TOML keys of ``simple run STUDY --print-config``.
* ``execute(...)``: ``simple execute`` in process; ``run_study(...)``: ``simple run``.
* ``gymnasium.make("SimpleBimanual/CrateSync-v0")`` (also ``CrateAsync-v0``, ``Handover-v0``):
  the dual-arm tasks as Gymnasium environments, shaped like gym-aloha.
* ``SimplePolicyAdapter``: SIMPLe as a policy of those environments, beside learned ones.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable, Mapping, Optional

from . import _core
from ._core import SimulationError, mujoco_version
from .config import Config
from .envs import SimpleBimanualEnv, TASKS, register_envs
from .policies import SimplePolicyAdapter, rollout

__all__ = [
    "Config",
    "Demo",
    "SimpleBimanualEnv",
    "SimplePolicyAdapter",
    "SimulationError",
    "TASKS",
    "execute",
    "load_demo",
    "mujoco_version",
    "read_csv",
    "rollout",
    "run_study",
]

Demo = _core.Demo


def load_demo(path: "os.PathLike[str] | str", rate_hz: float = 30.0, arm: str = "right") -> Demo:
    """Reads a demonstration: our CSV, an authors' ``.npz`` (``rate_hz``: its sample rate; a
    single-arm file stands for ``arm``) or a ``simple execute`` run folder."""
    return _core.Demo.load(os.fspath(path), rate_hz, arm)


def read_csv(path: "os.PathLike[str] | str"):
    """A CSV of ours (units in the header) as a pandas DataFrame; empty cells are missing."""
    import pandas as pd

    return pd.read_csv(path)


class Run:
    """A run folder written by ``execute`` (``simple execute``'s files)."""

    def __init__(self, folder: Path, summary: str):
        self.folder = Path(folder)
        self.summary = summary

    def trajectory(self):
        """``trajectory.csv`` as a DataFrame: one row per arm and logged instant, world frame."""
        return read_csv(self.folder / "trajectory.csv")

    def safety(self):
        """``safety.csv``: the run's torque, torque-rate, speed and force peaks per arm."""
        return read_csv(self.folder / "safety.csv")

    def executed(self) -> Demo:
        """What the arms did, as a demonstration (``executed.csv``)."""
        return load_demo(self.folder / "executed.csv")

    def __repr__(self) -> str:
        return f"Run({str(self.folder)!r}: {self.summary.strip()})"


def execute(
    scene: "os.PathLike[str] | str",
    left: Optional[Demo] = None,
    right: Optional[Demo] = None,
    *,
    config: Optional[Config] = None,
    coupled: bool = False,
    log_rate_hz: float = 50.0,
    out: "os.PathLike[str] | str | None" = None,
) -> Run:
    """``simple execute SCENE --demo left=... --demo right=... [--coupled]`` in process, with
    ``config``'s ``policy``, ``controller`` and ``execution`` sections (``Config.session()``).
    Writes the run folder ``out`` (a new temporary folder if None) and returns it."""
    cfg = config or Config.session()
    sets = list(cfg.sets) + (["controller.coupling=true"] if coupled else [])
    folder = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="simple-execute-"))
    summary = _core.execute(
        os.fspath(scene), os.fspath(folder), left, right, [os.fspath(f) for f in cfg.files], sets, log_rate_hz
    )
    return Run(folder, summary)


class StudyResult:
    """A study's output folder (``summary.csv`` and the study's other files)."""

    def __init__(self, folder: Path, summary: str):
        self.folder = Path(folder)
        self.summary = summary

    def table(self, name: str = "summary.csv"):
        """One of the study's CSV files as a DataFrame."""
        return read_csv(self.folder / name)

    def __repr__(self) -> str:
        return f"StudyResult({str(self.folder)!r})"


def run_study(
    name: str,
    out: "os.PathLike[str] | str",
    *,
    config: Optional[Config] = None,
    quick: bool = False,
    jobs: int = 1,
) -> StudyResult:
    """``simple run NAME --out OUT`` (``--quick`` for the reduced sizes) with ``config``
    (``Config.study(name, ...)``); the GIL is released while it runs."""
    cfg = config or Config.study(name, quick=quick)
    summary = _core.run_study(
        name, os.fspath(out), [os.fspath(f) for f in cfg.files], list(cfg.sets), quick, jobs
    )
    return StudyResult(Path(out), summary)


register_envs()
