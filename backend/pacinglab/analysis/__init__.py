"""Rides analysed against the model and against each other: a recorded ride replayed on its own
course (`replay`), and two rides of one course compared kilometre by kilometre with the reasons
in a coach's words (`traces`, `compare`, `reasons`). NumPy, SciPy and pyproj; above physics, io
and solver."""
