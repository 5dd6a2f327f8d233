"""What a run shows: figures, pictures, video, pages, sweep reports, log, progress."""
