"""The app layer: the composition roots that wire the units together, and every CLI.

The units (:mod:`apprentice.dialogue`, :mod:`apprentice.robot`, :mod:`apprentice.speech`,
:mod:`apprentice.knowledge`, :mod:`apprentice.skills`, ...) never import this package; it is the
only place that knows all of them. :mod:`~apprentice.app.session` builds a whole dialogue system
in one process, :mod:`~apprentice.app.chat` and :mod:`~apprentice.app.demo` run sessions, and
:mod:`~apprentice.app.cli` is the ``apprentice`` command, one module per sub-command in
:mod:`apprentice.app.commands`.
"""
