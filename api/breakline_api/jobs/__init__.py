"""Asynchronous jobs: contours, DEMs and surface builds in the background.

``queue`` is the persistent queue (the ``jobs`` table of the data dir's
SQLite database, shared by the server processes), ``worker`` the threads of
one process that claim and run jobs (liveness, recovery, cleanup),
``progress`` a running job's progress and cancellation hook, and ``runners``
the work of each job type.
"""
