"""Training checkpoints in Redis: the latest saved state of each running job.

A worker saves its job's model (and replay buffer when small) every
``checkpoint_interval_s``; a later attempt of the same job (after a lost worker or a
graceful hand-back) resumes from it instead of step 0. One hash per job holds the latest
checkpoint only. A write carries the attempt's lease token and is refused if that lease is
no longer the job's, so a zombie attempt cannot replace a newer attempt's checkpoint. The
checkpoint is deleted when the job finishes; it expires after the job retention anyway.

Like policies, checkpoints are only written by our workers and only loaded from here
(loading one unpickles it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import redis

from services.keys import Keys

__all__ = ["CheckpointStore", "StoredCheckpoint"]

# KEYS: checkpoint, job; ARGV: token, ttl, timesteps, model, buffer ('' = none)
_LUA_PUT = """
if redis.call('HGET', KEYS[2], 'lease') ~= ARGV[1] then return 0 end
redis.call('DEL', KEYS[1])
redis.call('HSET', KEYS[1], 'timesteps', ARGV[3], 'model', ARGV[4], 'buffer', ARGV[5])
redis.call('EXPIRE', KEYS[1], ARGV[2])
return 1
"""


@dataclass(frozen=True)
class StoredCheckpoint:
    """A checkpoint read back: the step count, the model zip, the replay buffer (or None)."""

    timesteps: int
    model: bytes
    buffer: bytes | None

    @property
    def size_bytes(self) -> int:
        """Bytes of the model and buffer together."""
        return len(self.model) + len(self.buffer or b"")


class CheckpointStore:
    """Checkpoints of all jobs; bytes kept as-is (``decode_responses=False`` client)."""

    def __init__(self, client: redis.Redis, keys: Keys, *, retention_s: int) -> None:
        self._r: Any = client
        self._k = keys
        self._retention_s = retention_s
        self._put = client.register_script(_LUA_PUT)

    def put(
        self, job_id: str, token: str, timesteps: int, model: bytes, buffer: bytes | None
    ) -> bool:
        """Replace the job's checkpoint; false (nothing written) if ``token`` lost the lease."""
        return bool(
            self._put(
                keys=[self._k.checkpoint(job_id), self._k.job(job_id)],
                args=[token, self._retention_s, timesteps, model, buffer or b""],
            )
        )

    def get(self, job_id: str) -> StoredCheckpoint | None:
        """The job's latest checkpoint, or ``None``."""
        t, model, buffer = self._r.hmget(
            self._k.checkpoint(job_id), ["timesteps", "model", "buffer"]
        )
        if t is None or not model:
            return None
        return StoredCheckpoint(int(t), bytes(model), bytes(buffer) if buffer else None)

    def delete(self, job_id: str) -> None:
        """Forget the job's checkpoint (it finished)."""
        self._r.delete(self._k.checkpoint(job_id))
