"""The RAA3C's tables: ``table-11-1`` (Tab. 11.1, Fig. 11.3/11.4), ``fig-11-5`` (context
image size) and ``fig-11-6`` (the LSTM the context starts)."""
