//! The SAIN agent.
