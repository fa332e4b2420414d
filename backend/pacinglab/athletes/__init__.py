"""Athletes: a coach's athletes, their profile (athlete.json) and its history."""
