//! The `dpd-solver` binary: usage without a subcommand, clear errors, JSON output (the tests
//! every particle solver binary passes, `particles::solver_cli_tests`).

// bench: n = 3 x 100 in the 5 x 5 x 4 box
particles::solver_cli_tests!(env!("CARGO_BIN_EXE_dpd-solver"), "table2", 300);
