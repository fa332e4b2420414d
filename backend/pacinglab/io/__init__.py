"""Readers for activity files (FIT, TCX, GPX, CSV): pure Python, no web or database imports."""
