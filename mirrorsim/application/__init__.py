"""The application: the commands, a config composed and checked, a run executed, sweeps
launched in batches, signals turned into one line."""
