"""Config section readers, one module per section.

Each module defines a frozen dataclass for its section and its reader, named in
:data:`auvcli.config.scenario.SECTION_READERS` (imported only when a config has the section or its
defaults are asked for); the reader receives a
:class:`auvcli.config.reader.Table` (call ``finish()`` at the end so unknown keys fail)
and the config file's folder, and must return defaults when the table is empty.
"""
