"""Password hashing off the request threads: a small executor of its own.

An argon2id hash or check takes tens of milliseconds of CPU and 64 MiB of memory on purpose.
Run in the request threads, 40 concurrent wrong sign-ins took all 40 of them, and the database
sessions the routes hold, for seconds: another user's `GET /users/me` waited up to 6.5–10 s
(`benchmarks/bench_login.py` on 2 loaded cores; 65–152 ms at most with this executor). Here at
most `workers` hashes run at once, on threads that serve nothing else; the rest wait in the
executor's queue without holding a request thread or a database session, so every other route
keeps answering.
"""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from pacinglab.users import passwords

T = TypeVar("T")


def default_workers() -> int:
    """Half the machine's cores, at least one: the other half stays for everything else."""
    return max(1, (os.cpu_count() or 2) // 2)


class PasswordHashing:
    """Hash and check passwords on `workers` threads of their own."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or default_workers()
        self._executor = ThreadPoolExecutor(
            max_workers=self.workers, thread_name_prefix="password-hashing"
        )

    async def hash(self, password: str) -> str:
        """The argon2id hash of `password`."""
        return await self._run(passwords.hash_password, password)

    async def verify(self, password_hash: str, password: str) -> bool:
        """Whether `password` matches `password_hash`."""
        return await self._run(passwords.verify_password, password_hash, password)

    async def _run(self, function: Callable[..., T], *args: Any) -> T:
        return await asyncio.get_running_loop().run_in_executor(self._executor, function, *args)

    def close(self) -> None:
        """Stop the threads once the hashes under way are done."""
        self._executor.shutdown(wait=True, cancel_futures=True)
