"""What a run keeps on disk: recordings, atomic writes, locks, finished runs, locations."""
