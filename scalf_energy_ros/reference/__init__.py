"""Independent reference implementations used to validate the model (tests, benchmarks)."""
