//! bindings (being written)
