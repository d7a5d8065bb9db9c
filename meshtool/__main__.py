"""python -m meshtool: the same as the `meshtool` command."""

from .cli import main

main(prog_name="meshtool")
