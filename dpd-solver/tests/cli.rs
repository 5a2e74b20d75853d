//! The `dpd-solver` binary: usage without a subcommand, clear errors, JSON output (the checks
//! shared with `md-solver` are in `particles::cli::testing`).

use particles::cli::testing as cli;

const BIN: &str = env!("CARGO_BIN_EXE_dpd-solver");

#[test]
fn no_subcommand_prints_usage_and_fails() {
    cli::assert_usage_without_subcommand(BIN);
}

#[test]
fn invalid_flags_give_clear_errors() {
    cli::assert_clear_flag_errors(BIN);
}

#[test]
fn bench_json_reports_throughput() {
    let v = cli::bench_json(BIN, "table2");
    assert_eq!(v["particles"], 300); // n = 3 x 100
}

#[test]
fn pressure_force_table_is_cached() {
    cli::assert_pressure_table_cached(BIN, "table1");
}
