"""`python -m mazebot` is the `mazebot` command."""

from mazebot.cli import main

raise SystemExit(main())
