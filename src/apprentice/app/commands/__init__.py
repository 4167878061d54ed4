"""The sub-commands of ``apprentice``: each has ``add_arguments(parser)`` and ``run(args)``."""
