//! `dynamics`'s integration tests, one binary: a module a concern.

mod common;
mod physics;
mod urdf_errors;
