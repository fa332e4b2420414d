"""Tests of the storage, job and service layers."""
