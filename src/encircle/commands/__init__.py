"""CLI sub-commands, one module each (registered in encircle.cli.COMMAND_MODULES)."""
