"""Recording and archiving (docs/recording.md): thin edges around the engines' ``on_chunk``.

* :mod:`.rerun_io` — ``RerunLogger``: live Rerun streaming, ``.rrd`` recordings;
* :mod:`.mcap_io` — ``ArchiveWriter``, ``write_results``, ``simulate_archived``: MCAP archives;
* :mod:`.replay` — ``read_archive``, ``finished_instances``, ``ArchiveError``;
* :mod:`.cdr` — the archive's ROS 2 message schemas and their numpy CDR codec.

Nothing is imported here, so archiving does not pay for importing ``rerun`` and back.
"""
