//! `reference`'s integration tests, one binary: the output layout the
//! mission file states, and the plan over it.

mod layout;
mod planner;
