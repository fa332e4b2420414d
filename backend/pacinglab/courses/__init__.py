"""Courses: uploaded road profiles, stored cleaned and with the original file."""
