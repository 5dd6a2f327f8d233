"""What a run keeps on disk: recordings and their Minari export, atomic writes, locks, finished
runs, where a run writes, damaged shared files."""
