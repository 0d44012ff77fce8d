"""mazebot: run a maze-escape robot from behaviour trees written in YAML."""

__version__ = "0.1.0"
