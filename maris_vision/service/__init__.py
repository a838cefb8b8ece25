"""The live pose service over ZeroMQ (issue 5)."""
