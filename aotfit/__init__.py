"""aotfit: friction-model identification from tribometer and shaker-rig logs."""

__version__ = "0.1.0"
