"""The campaign directory: a manifest, one JSON per finished run (written atomically), the outputs.

``DIR/campaign-manifest.json`` marks a directory as a campaign's and holds the settings its runs
share; ``DIR/runs/<scenario>-seed<N>.json`` is one finished run (its conditions, settings and the
summary of ``lgp30 run``). A run is stored the moment it finishes, through a temporary file and
``os.replace``, so an interrupted campaign leaves only whole files and resumes where it stopped.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from daq import __version__
from daq.campaign.plan import Settings, Task
from model.errors import ParameterError

MANIFEST = "campaign-manifest.json"
RUNS = "runs"
#: files the campaign writes besides its runs (rewritten by each campaign in the directory)
OUTPUTS = (
    "campaign.csv",
    "campaign.parquet",
    "campaign.json",
    "force-deflation.png",
    "force-speed.png",
    "recordings",
)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same directory and ``os.replace``.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    text : str
        Its content.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class CampaignStore:
    """The runs stored in ``root`` under ``settings``; see the module docstring.

    Parameters
    ----------
    root : pathlib.Path
        The campaign directory.
    settings : daq.campaign.plan.Settings
        What every run shares.
    force : bool, optional
        Use ``root`` even if it holds something else, or a campaign with other settings.

    Raises
    ------
    model.errors.ParameterError
        If ``root`` is not a directory, not a campaign's, or one with other settings (without ``force``).
    """

    def __init__(self, root: Path, settings: Settings, *, force: bool = False) -> None:
        self.root = root
        self.settings = settings
        self._check(force)
        (root / RUNS).mkdir(parents=True, exist_ok=True)
        manifest = {"lgp30_campaign": 1, "software": __version__, "settings": settings.as_dict()}
        write_atomic(root / MANIFEST, json.dumps(manifest, indent=2, sort_keys=True) + "\n")

    def _check(self, force: bool) -> None:
        if self.root.exists() and not self.root.is_dir():
            raise ParameterError(f"--out: {self.root} exists and is not a directory")
        if force or not self.root.exists():
            return
        manifest = self.root / MANIFEST
        if not manifest.exists():
            others = sorted(p.name for p in self.root.iterdir())
            if others:
                raise ParameterError(
                    f"--out: {self.root} is not a campaign directory (it holds {others[0]!r}); "
                    "choose another or add --force"
                )
            return
        try:
            stored = json.loads(manifest.read_text(encoding="utf-8"))["settings"]
        except (ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"--out: {manifest} is damaged ({exc}); add --force to start anew") from None
        if stored != self.settings.as_dict():
            raise ParameterError(
                f"--out: {self.root} holds a campaign with other settings {stored}; "
                "choose another directory or add --force"
            )

    def path(self, task: Task) -> Path:
        """The file of ``task``'s result.

        Parameters
        ----------
        task : daq.campaign.plan.Task
            The run.

        Returns
        -------
        pathlib.Path
            ``root/runs/<key>.json``.
        """
        return self.root / RUNS / f"{task.key}.json"

    def load(self, task: Task) -> dict | None:
        """The stored result of ``task`` under this store's settings.

        Parameters
        ----------
        task : daq.campaign.plan.Task
            The run.

        Returns
        -------
        dict or None
            The result, or None (not run, or other settings).
        """
        try:
            result = json.loads(self.path(task).read_text(encoding="utf-8"))
        except (FileNotFoundError, ValueError):
            return None
        if result.get("settings") != self.settings.as_dict() or "summary" not in result:
            return None
        return result

    def save(self, result: dict) -> None:
        """Store one finished run (atomically).

        Parameters
        ----------
        result : dict
            The run's result, with its ``key``.
        """
        path = self.root / RUNS / f"{result['key']}.json"
        write_atomic(path, json.dumps(result, indent=2, sort_keys=True) + "\n")
