"""The linear learners' tables and search, whose plan, runs and reports are the Rust
package's (``scaffolding experiment table-9/10``, ``scaffolding tune-linear``): ``table-9``,
``table-10`` and ``tune-linear``, spread over processes or a Ray cluster. No torch needed."""
