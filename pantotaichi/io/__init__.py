"""Recording and archiving (docs/recording.md): thin edges around the engines' ``on_chunk``;
they write and read, the ensemble runner (:mod:`pantotaichi.ensemble`) runs.

* :mod:`.rerun_io` — ``RerunLogger``: live Rerun streaming, ``.rrd`` recordings;
* :mod:`.mcap_io` — ``ArchiveWriter``, ``ArchiveFeed`` (the archive as a sink of the ensemble
  runner), ``write_results``, ``finished_results``: MCAP archives;
* :mod:`.replay` — ``read_archive``, ``finished_instances``, ``ArchiveError``;
* :mod:`.cdr` — the archive's ROS 2 message schemas and their numpy CDR codec.

Nothing is imported here, so archiving does not pay for importing ``rerun`` and back.
"""
