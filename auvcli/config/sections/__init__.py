"""Config section readers, one module per section.

Each module defines a frozen dataclass for its section and registers a reader with
:func:`auvcli.config.scenario.register_section`; the reader receives a
:class:`auvcli.config.reader.Table` (call ``finish()`` at the end so unknown keys fail)
and the config file's folder, and must return defaults when the table is empty.
"""
