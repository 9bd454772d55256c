"""The process's BLAS thread pools as threadpoolctl sees them, for tests of a take's setting."""

from __future__ import annotations


def blas_threads() -> dict[str, int]:
    """Threads of each loaded BLAS library, by its file (numpy's and OpenCV's OpenBLAS are
    two): ``{".../libopenblas64_p-r0-....so": 2, ...}``."""
    from threadpoolctl import threadpool_info

    return {i["filepath"]: i["num_threads"] for i in threadpool_info()
            if i["user_api"] == "blas"}
