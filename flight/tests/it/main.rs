//! `flight`'s integration tests, one binary: a module a concern.

mod direct_model;
mod rpem;
mod sliding_mode;
