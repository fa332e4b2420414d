"""Sign-in throttling: exponential back-off per account and per client address.

Every sign-in attempt counts against two keys, the email it names (known or not, so that the
answer does not tell which accounts exist) and the address it comes from. A key's first
`free_attempts` attempts go through at once; after that, each next attempt must wait
`base_delay_s · 2^(n − free_attempts)` s after the previous one (n: attempts counted so far),
at most `max_delay_s`. An attempt that comes too early is refused without checking the
password (429 with `Retry-After`) and does not count. An attempt counts when it starts, so a
burst of concurrent attempts is throttled as if they came one after another. A successful
sign-in forgets its account's attempts and gives back the one it counted against its address;
a key with no attempt for `forget_after_s` is forgotten.

The counts live in the server process's memory (the service runs one process per database),
at most `max_keys` of them: past that, the forgotten keys are dropped at once, then those
still within their free attempts (they hold nobody back yet).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class _Attempts:
    count: int
    last_s: float


@dataclass(frozen=True)
class Backoff:
    """How one kind of key is throttled."""

    free_attempts: int
    base_delay_s: float
    max_delay_s: float

    def delay_s(self, attempts: int) -> float:
        """The wait after `attempts` counted attempts before the next one may start."""
        if attempts < self.free_attempts:
            return 0.0
        return min(self.max_delay_s, self.base_delay_s * 2.0 ** (attempts - self.free_attempts))


ACCOUNT_BACKOFF = Backoff(free_attempts=5, base_delay_s=1.0, max_delay_s=900.0)
"""Per email: five tries, then 1 s, 2 s, 4 s … up to 15 minutes between tries."""
ADDRESS_BACKOFF = Backoff(free_attempts=20, base_delay_s=1.0, max_delay_s=900.0)
"""Per client address, which several people may share (an office, a proxy): twenty tries."""
FORGET_AFTER_S = 3600.0
MAX_KEYS = 100_000


class LoginThrottle:
    """The attempt counts of sign-in keys (module docstring); safe to use from any thread."""

    def __init__(
        self,
        *,
        account: Backoff = ACCOUNT_BACKOFF,
        address: Backoff = ADDRESS_BACKOFF,
        forget_after_s: float = FORGET_AFTER_S,
        max_keys: int = MAX_KEYS,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._backoffs = {"account": account, "address": address}
        self._forget_after_s = forget_after_s
        self._max_keys = max_keys
        self._clock = clock
        self._attempts: dict[tuple[str, str], _Attempts] = {}
        self._lock = threading.Lock()
        self._next_sweep_s = clock() + forget_after_s

    def begin(self, *, email: str, address: str) -> int:
        """Count a sign-in attempt and return 0, or return the seconds to wait (at least 1)
        when either key must wait; then nothing is counted."""
        keys = (("account", email.strip().lower()), ("address", address))
        with self._lock:
            now = self._clock()
            self._sweep(now)
            wait_s = max(self._wait_s(key, now) for key in keys)
            if wait_s > 0:
                return max(1, math.ceil(wait_s))
            for key in keys:
                entry = self._attempts.setdefault(key, _Attempts(0, now))
                entry.count += 1
                entry.last_s = now
            return 0

    def succeeded(self, *, email: str, address: str) -> None:
        """A sign-in passed: forget the account's attempts, give back the address's one."""
        with self._lock:
            self._attempts.pop(("account", email.strip().lower()), None)
            entry = self._attempts.get(("address", address))
            if entry is not None:
                entry.count = max(0, entry.count - 1)

    def _wait_s(self, key: tuple[str, str], now: float) -> float:
        entry = self._attempts.get(key)
        if entry is None:
            return 0.0
        delay = self._backoffs[key[0]].delay_s(entry.count)
        return max(0.0, entry.last_s + delay - now)

    def __len__(self) -> int:
        return len(self._attempts)

    def _sweep(self, now: float) -> None:
        full = len(self._attempts) >= self._max_keys
        if now < self._next_sweep_s and not full:
            return
        self._next_sweep_s = now + self._forget_after_s
        stale = [k for k, v in self._attempts.items() if now - v.last_s >= self._forget_after_s]
        for key in stale:
            del self._attempts[key]
        if len(self._attempts) >= self._max_keys:
            harmless = [
                k for k, v in self._attempts.items() if v.count < self._backoffs[k[0]].free_attempts
            ]
            for key in harmless:
                del self._attempts[key]
