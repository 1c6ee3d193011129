"""The two errors of campaigns: a bad campaign file, and a run record that does not match its key."""

from __future__ import annotations

from pathlib import Path

from pdsim.errors import ConfigError, PdsimError


class CampaignError(ConfigError):
    """The campaign file is invalid; raised before any run starts.

    A :class:`~pdsim.errors.ConfigError`, so the command line maps it to the
    same 'bad input' exit status as a bad ``pdsim run`` argument.
    """

    def __init__(self, file: Path, key: str, reason: str):
        super().__init__(key, reason)
        self.file = Path(file)
        self.key = key
        self.args = (f"{file}: {key}: {reason}",)


class RecordMismatch(PdsimError):
    """A run directory's contents do not hash to its name, or disagree with each other.

    Such a run is never reused or overwritten: a person has to look at it.
    """

    def __init__(self, path: Path, reason: str):
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"run record {path}: {reason}")
