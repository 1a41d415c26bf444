//! Per-family tests: a hand-computed satisfied case and a violated one.
use super::*;
