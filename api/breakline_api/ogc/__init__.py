"""OGC API – Processes – Part 1: Core (OGC 18-062r2) under ``/ogcapi``, over the same operations and jobs as ``/v1``."""
