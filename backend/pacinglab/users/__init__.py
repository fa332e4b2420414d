"""Users (coaches and athletes), their passwords and their API tokens."""
