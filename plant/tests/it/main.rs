//! `plant`'s integration tests, one binary: a module a concern.

mod dyn_eval_cli;
mod sensors;
