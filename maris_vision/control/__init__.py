"""Task-priority control of the UVMS (issue 6)."""
