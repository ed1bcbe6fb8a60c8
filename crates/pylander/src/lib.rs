//! Python bindings (built by maturin).
