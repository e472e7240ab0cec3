"""The deep Q-learner's table: ``table-10-3`` (Tab. 10.3, Fig. 10.5), learning from scratch
and through the four skill-transfer strategies."""
