//! `msgs`'s integration tests, one binary: a module a concern.

mod hil_document;
mod validation;
