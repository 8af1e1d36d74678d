"""Real third-party recordings: readers into the study layout and the real-data checks."""
