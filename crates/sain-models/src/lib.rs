//! Model operations behind traits.
