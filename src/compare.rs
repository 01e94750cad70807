//! `sffr compare`: CSMC against RSMC on the paper's three cases.
