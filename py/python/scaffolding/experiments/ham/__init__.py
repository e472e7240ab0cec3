"""The HAM's tables: ``table-12-1`` (Tab. 12.1, Fig. 12.5) and ``table-c1`` (Tab. C.1)."""
