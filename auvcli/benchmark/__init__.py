"""Batch-engine backends (NumPy reference, compiled numba kernel) and the throughput benchmark."""
