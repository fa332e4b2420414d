"""Background jobs: the queue interface, the embedded thread queue, the Celery queue
(`celery_queue`, imported only where it is used), the reaper and the job functions."""

from pacinglab.jobs.queue import JobQueue, RecordingJobQueue, ThreadJobQueue
from pacinglab.jobs.runner import JobContext, run_job

__all__ = ["JobContext", "JobQueue", "RecordingJobQueue", "ThreadJobQueue", "run_job"]
