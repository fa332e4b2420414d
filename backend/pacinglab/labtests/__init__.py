"""Lab tests: uploaded 3-minute all-out tests, interval tests and rides, and their fits."""
