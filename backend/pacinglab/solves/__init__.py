"""Solves: optimal pacing of an athlete on a course, computed by the job queue."""
