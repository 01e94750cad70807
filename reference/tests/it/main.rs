//! `reference`'s integration tests, one binary: the output layout the
//! mission file states, and the plan over it.

mod layout;
mod output_model;
mod planner;
