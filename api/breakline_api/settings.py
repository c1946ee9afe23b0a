"""Service settings, read from ``BREAKLINE_*`` environment variables.

Plain environment parsing into a validated pydantic model (no extra
dependency). Unsafe values (non-positive limits, an empty API key) are
refused when the settings are built, so a misconfigured server does not
start.

==============================  ===================================  ==============
variable                        meaning                              default
==============================  ===================================  ==============
``BREAKLINE_DATA_DIR``          SQLite metadata + surface files      ``./breakline-data``
``BREAKLINE_MAX_BODY_BYTES``    request body size limit (413)        64 MiB
``BREAKLINE_MAX_SURFACE_POINTS``  coordinates in one surface input   2,000,000
``BREAKLINE_MAX_ELEVATION_POINTS``  points in one elevations request 1,000,000
``BREAKLINE_MAX_RASTER_CELLS``  pixels in one DEM                    100,000,000
``BREAKLINE_MAX_RESPONSE_BYTES``  estimated size of a contours       64 MiB
                                answer (413 beyond, before tracing)
``BREAKLINE_MAX_JOB_RESULT_BYTES``  estimated size of a contours     1 GiB
                                job's result file (the job fails
                                with 413 before tracing)
``BREAKLINE_MAX_PREVIEW_PIXELS``  pixels in one preview PNG (about   4,000,000
                                170 bytes of memory each)
``BREAKLINE_CACHE_BYTES``       in-memory LRU of loaded surfaces     512 MiB
``BREAKLINE_PRODUCT_CACHE_BYTES``  built products (DEMs, contours,   2 GiB
                                meshes, previews) kept on disk, LRU
``BREAKLINE_API_KEYS``          comma-separated keys; empty: no auth  (none)
``BREAKLINE_CORS_ORIGINS``      comma-separated origins, ``*`` all   (none)
``BREAKLINE_JOB_WORKERS``       worker threads running jobs          2
                                (in each server process)
``BREAKLINE_MAX_RUNNING_JOBS``  jobs running at once in all server   (none: each
                                processes together; the others wait  process runs
                                queued                               ``JOB_WORKERS``)
``BREAKLINE_MAX_QUEUED_JOBS``   waiting jobs (all processes);        100
                                beyond: 429
``BREAKLINE_SYNC_BUILD_MAX_POINTS``  larger ``POST /v1/surfaces``    200,000
                                bodies become a build job (202)
``BREAKLINE_JOB_RETENTION_SECONDS``  finished jobs and their result    604,800 (7 days)
                                files are deleted this long after
                                they finished
``BREAKLINE_JOB_CLEANUP_SECONDS``  how often expired jobs are looked  60
                                for (also once at startup)
``BREAKLINE_EVAL_THREADS``      threads evaluating elevations and    number of CPUs
                                profiles (first come first served)   (at least 2)
``BREAKLINE_WORKERS``           server processes (``breakline serve``) 1
==============================  ===================================  ==============

The data dir must be writable: the server writes to it on every start and
all the time after (the job queue, the counters, the process liveness rows
in its SQLite database), so a read-only one is refused at start-up with a
one-line message (:func:`data_dir_problem`). If it stops being writable
while the server runs (remounted read-only, disk full), the requests that
write get a 503 problem and the reads still work.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["Settings", "data_dir_problem"]

_PREFIX = "BREAKLINE_"


def data_dir_problem(data_dir: Path) -> str | None:
    """Why the server cannot use ``data_dir`` (created if missing), or None: it must be able to write there."""
    try:
        Path(data_dir).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=data_dir, prefix=".write-test-"):
            pass
    except OSError as exc:
        return f"the data dir {str(data_dir)!r} is not writable ({exc.strerror}); the server needs to write there"
    return None


def _csv(value: str) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()]


class Settings(BaseModel):
    """Validated service settings (immutable)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    data_dir: Path = Field(default=Path("breakline-data"), description="metadata database and surface files")
    max_body_bytes: int = Field(default=64 * 1024 * 1024, gt=0, description="request body limit in bytes")
    max_surface_points: int = Field(default=2_000_000, gt=0, description="coordinates in one surface input")
    max_elevation_points: int = Field(default=1_000_000, gt=0, description="points in one elevations request")
    max_raster_cells: int = Field(default=100_000_000, gt=0, description="pixels in one DEM")
    max_response_bytes: int = Field(
        default=64 * 1024 * 1024, gt=0, description="estimated bytes of a contours answer (413 beyond)"
    )
    max_job_result_bytes: int = Field(
        default=1024 * 1024 * 1024, gt=0, description="estimated bytes of a contours job's result file"
    )
    max_preview_pixels: int = Field(default=4_000_000, gt=0, description="pixels in one preview PNG")
    cache_bytes: int = Field(default=512 * 1024 * 1024, ge=0, description="LRU cache of loaded surfaces")
    product_cache_bytes: int = Field(
        default=2 * 1024 * 1024 * 1024, ge=0, description="built products kept on disk (LRU by last use)"
    )
    job_workers: int = Field(default=2, gt=0, le=64, description="worker threads running jobs")
    max_queued_jobs: int = Field(default=100, gt=0, description="jobs waiting at most (429 beyond)")
    max_running_jobs: int | None = Field(
        default=None,
        gt=0,
        description="jobs running at once over all server processes; None: BREAKLINE_JOB_WORKERS per process",
    )
    sync_build_max_points: int = Field(
        default=200_000, gt=0, description="POST /v1/surfaces with more coordinates returns a build job (202)"
    )
    eval_threads: int = Field(
        default_factory=lambda: max(2, os.cpu_count() or 2),
        gt=0,
        le=256,
        description="threads evaluating elevations and profiles",
    )
    job_retention_seconds: float = Field(
        default=7 * 24 * 3600.0, gt=0, allow_inf_nan=False, description="finished jobs are deleted this long after"
    )
    job_cleanup_seconds: float = Field(
        default=60.0, gt=0, allow_inf_nan=False, description="interval of the expired-job cleanup"
    )
    api_keys: tuple[str, ...] = Field(default=(), description="accepted API keys; empty: no authentication")
    cors_origins: tuple[str, ...] = Field(default=(), description="allowed CORS origins; empty: no CORS")

    @field_validator("api_keys")
    @classmethod
    def _keys_not_blank(cls, keys: tuple[str, ...]) -> tuple[str, ...]:
        for i, k in enumerate(keys):
            if not k or k != k.strip():
                raise ValueError(f"API key {i} is empty or has surrounding blanks")
            if len(k) < 8:
                raise ValueError(f"API key {i} is shorter than 8 characters")
        return keys

    @property
    def auth_enabled(self) -> bool:
        return bool(self.api_keys)

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides: object) -> Settings:
        """Settings from ``BREAKLINE_*`` variables (default ``os.environ``), then ``overrides``."""
        env = os.environ if environ is None else environ
        values: dict[str, object] = {}
        for name in (
            "data_dir",
            "max_body_bytes",
            "max_surface_points",
            "max_elevation_points",
            "max_raster_cells",
            "max_response_bytes",
            "max_job_result_bytes",
            "max_preview_pixels",
            "cache_bytes",
            "product_cache_bytes",
            "job_workers",
            "max_queued_jobs",
            "max_running_jobs",
            "sync_build_max_points",
            "job_retention_seconds",
            "job_cleanup_seconds",
            "eval_threads",
        ):
            raw = env.get(_PREFIX + name.upper())
            if raw is not None and raw.strip():
                values[name] = raw.strip()
        for name in ("api_keys", "cors_origins"):
            raw = env.get(_PREFIX + name.upper())
            if raw is not None:
                values[name] = tuple(_csv(raw))
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls.model_validate(values)
