//! The example solver of docs/protocol.md, `proto/examples/couette_region.rs`, runs under the
//! real coupler: named for a region with `--region NAME.binary=PATH`, alone (all three layers of
//! `ns-ns-couette`) and beside two `ns-solver` layers; and its Python twin,
//! `proto/examples/python/couette_region.py`, where a Python with the iceoryx2 package is found.

use std::path::PathBuf;
use std::process::Command;
use tests::*;

/// The example binary, built (release or debug as the tests are) every time: an example left
/// from before a change of the wire types would be refused by the coupler's channels
/// (`IncompatibleTypes`), and cargo does nothing when it is up to date.
fn example() -> PathBuf {
    let p = bin_dir().join("examples").join("couette_region");
    let mut c = Command::new(env!("CARGO"));
    // `--workspace`: the features of the workspace build (`cargo test --workspace` builds the
    // examples too), so that this is a no-op after it instead of a rebuild of proto's
    // dependencies with proto's features alone
    c.args(["build", "--workspace", "--example", "couette_region"])
        .current_dir(root());
    if bin_dir().ends_with("release") {
        c.arg("--release");
    }
    assert!(
        c.status().expect("cargo build").success(),
        "building the example failed"
    );
    assert!(p.is_file(), "{} not found after building", p.display());
    p
}

/// Run `ns-ns-couette` with the example in `regions`; returns summary.json after checking
/// that the run converged and the example's handshake was accepted.
fn run(tag: &str, regions: &[&str]) -> serde_json::Value {
    let ex = example();
    let out = out_dir(tag);
    let flags: Vec<String> = regions
        .iter()
        .map(|r| format!("{r}.binary={}", ex.display()))
        .collect();
    let extra: Vec<&str> = flags
        .iter()
        .flat_map(|f| ["--region", f.as_str()])
        .collect();
    let o = coupler_run(&case("ns-ns-couette.toml"), &out, &extra);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for name in regions {
        let r = &s["regions"][name];
        assert_eq!(r["solver"], "ns", "the handshake's announced model: {r}");
        let d = r["describe"].as_str().unwrap_or_default();
        assert!(d.starts_with("couette_region"), "describe of {name}: {r}");
    }
    s
}

fn linf(s: &serde_json::Value) -> f64 {
    s["errors"]["profile"]["linf_rel"]
        .as_f64()
        .unwrap_or_else(|| panic!("errors.profile.linf_rel missing in {s:#}"))
}

/// Three analytic layers: every layer is exactly linear between its boundary values, so the
/// only error is the unconverged Schwarz remainder. The run stops when the per-iteration change
/// stays below 1e-9·U for 5 iterations; the sequential Schwarz sweep (top, middle, bottom) of
/// three linear layers of width 8 overlapping by 2 shrinks the error by a factor tending to
/// 0.75 per iteration (iterating the layers' interpolation weights 6/8 and 2/8), so the
/// remainder is below 0.75/(1 − 0.75)·1e-9·U = 3e-9·U. Bound 1e-8·U.
#[test]
fn example_solver_runs_every_layer() {
    let s = run("example-all", &["top", "middle", "bottom"]);
    let e = linf(&s);
    println!(
        "couette_region ×3: iterations {} linf_rel {e:.2e}",
        s["iterations"]
    );
    assert!(e < 1e-8, "linf_rel {e}");
}

/// The example as the middle layer between two `ns-solver` layers: the MAC layers represent the
/// linear profile exactly, so the bound is the NS layers' Schwarz remainder, as for the all-NS
/// case (tests/tests/ns_coupling.rs, 1e-6·U).
#[test]
fn example_solver_between_ns_layers() {
    let s = run("example-middle", &["middle"]);
    let e = linf(&s);
    println!(
        "couette_region in the middle: iterations {} linf_rel {e:.2e}",
        s["iterations"]
    );
    assert!(e < 1e-6, "linf_rel {e}");
}

/// `ns-ns-couette.toml` split around its middle NS region: the text before `name = "middle"`,
/// the region's keys between `solver = "ns"` and its `ns` grid, and the text after the grid.
fn middle_region_parts() -> (String, String, String) {
    let text = std::fs::read_to_string(case("ns-ns-couette.toml")).expect("read ns-ns-couette");
    let (head, rest) = text
        .split_once("name = \"middle\"\nsolver = \"ns\"\n")
        .expect("the middle region of ns-ns-couette");
    let (middle, tail) = rest
        .split_once("ns = { nx = 4, ny = 32 }\n")
        .expect("the middle region's grid");
    (head.to_string(), middle.to_string(), tail.to_string())
}

/// The example under its own solver name, as a third-party solver is named: the middle layer
/// of `ns-ns-couette` says `solver = "couette-example"` and `binary = PATH` (no `ns` grid: the
/// example has none), in a case written beside the run. The coupler launches that binary and
/// accepts its handshake (a third-party name is not checked against the announced model); the
/// bound is the NS layers' Schwarz remainder, as in `example_solver_between_ns_layers`. The
/// same region without `binary` is refused by `coupler check` with the key `solver`.
#[test]
fn example_solver_under_its_own_name() {
    let ex = example();
    let out = out_dir("example-named");
    let (head, middle, tail) = middle_region_parts();
    let named = |binary: &str| {
        format!("{head}name = \"middle\"\nsolver = \"couette-example\"\n{binary}{middle}{tail}")
    };
    let dir = out.with_extension("cases");
    std::fs::create_dir_all(&dir).expect("create case dir");
    let with = dir.join("named.toml");
    std::fs::write(
        &with,
        named(&format!("binary = {:?}\n", ex.display().to_string())),
    )
    .expect("write case");
    let without = dir.join("named-without-binary.toml");
    std::fs::write(&without, named("")).expect("write case");

    let o = coupler_run(&with, &out, &[]);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    let d = s["regions"]["middle"]["describe"]
        .as_str()
        .unwrap_or_default();
    assert!(d.starts_with("couette_region"), "describe of middle: {s:#}");
    let e = linf(&s);
    assert!(e < 1e-6, "linf_rel {e}");

    let o = coupler()
        .arg("check")
        .arg(&without)
        .output()
        .expect("coupler check");
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("key `region[1] (middle).solver`") && err.contains("binary = \"PATH\""),
        "{}",
        show(&o)
    );
}

/// The launcher of the Python example, `proto/examples/python/couette_region`: it runs
/// `couette_region.py` with `$TD_PYTHON`, else `python3`, as the coupler's child.
fn python_example() -> PathBuf {
    root().join("proto/examples/python/couette_region")
}

/// Whether the Python the launcher will use (`TD_PYTHON`, else `python3`) has `tomllib` and the
/// iceoryx2 package of the Rust side's version (0.10, Cargo.lock); prints why not.
fn python_ready(test: &str) -> bool {
    let py = std::env::var("TD_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = "import tomllib, importlib.metadata as m, iceoryx2; print(m.version('iceoryx2'))";
    let why = match Command::new(&py).args(["-c", probe]).output() {
        Err(e) => format!("cannot run `{py}`: {e}"),
        Ok(o) if !o.status.success() => format!(
            "`{py}` cannot import tomllib and iceoryx2: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or_default()
        ),
        Ok(o) => {
            let v = String::from_utf8_lossy(&o.stdout).trim().to_string();
            if v.starts_with("0.10.") {
                return true;
            }
            format!("`{py}` has iceoryx2 {v}, the Rust side uses 0.10")
        }
    };
    println!(
        "skipped: {test}: {why} (set TD_PYTHON to a Python >= 3.11 with `pip install iceoryx2==0.10.0`)"
    );
    false
}

/// `ns-ns-couette` with every layer solved by `binary`, the `--set` overrides `sets`; returns
/// the run folder after checking that the run converged with `binary`'s handshake.
fn run_all_layers(tag: &str, binary: &std::path::Path, sets: &[&str], describe: &str) -> PathBuf {
    let out = out_dir(tag);
    let flags: Vec<String> = ["top", "middle", "bottom"]
        .iter()
        .map(|r| format!("{r}.binary={}", binary.display()))
        .collect();
    let mut extra: Vec<&str> = flags
        .iter()
        .flat_map(|f| ["--region", f.as_str()])
        .collect();
    extra.extend(sets.iter().flat_map(|s| ["--set", s]));
    let o = coupler_run(&case("ns-ns-couette.toml"), &out, &extra);
    assert!(o.status.success(), "{}", show(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "converged", "{s:#}");
    for name in ["top", "middle", "bottom"] {
        let r = &s["regions"][name];
        assert_eq!(r["solver"], "ns", "the handshake's announced model: {r}");
        let d = r["describe"].as_str().unwrap_or_default();
        assert!(d.starts_with(describe), "describe of {name}: {r}");
    }
    out
}

/// The Python solver and the Rust example in the same run: the three analytic layers (accuracy
/// bound 1e-8·U as in `example_solver_runs_every_layer`), and the cut and the residual history
/// byte for byte equal to those of the Rust example, which does the same IEEE-754 double
/// operations in the same order (the layer's Couette profile, the mean of the side's values
/// summed left to right, the unit factors of Eq. 13).
fn python_against_rust(tag: &str, sets: &[&str]) {
    let py = run_all_layers(
        &format!("{tag}-py"),
        &python_example(),
        sets,
        "couette_region.py",
    );
    let e = linf(&summary(&py));
    println!("couette_region.py ×3 {sets:?}: linf_rel {e:.2e}");
    assert!(e < 1e-8, "linf_rel {e}");
    let rs = run_all_layers(&format!("{tag}-rs"), &example(), sets, "couette_region (");
    for f in ["profile.csv", "residuals.csv"] {
        let read = |d: &PathBuf| {
            std::fs::read(d.join(f)).unwrap_or_else(|e| panic!("{}: {e}", d.join(f).display()))
        };
        assert!(
            read(&py) == read(&rs),
            "{f} of the Python solver ({}) differs from the Rust example's ({})",
            py.display(),
            rs.display()
        );
    }
}

/// docs/protocol.md is enough for a solver in another language: the Python example, written
/// against it with the iceoryx2 Python package, solves every layer.
#[test]
fn python_solver_matches_the_rust_example() {
    if python_ready("python_solver_matches_the_rust_example") {
        python_against_rust("python-all", &[]);
    }
}

/// The same with two layers in their own units (`[region.units]`, Eq. 13), given as `--set`
/// overrides that the solver applies itself: the top layer converts its moving wall (u = 5 in
/// case units, 7.5 in its own) and both their extents; a wall left unconverted is 1/3 U off.
#[test]
fn python_solver_in_its_own_units() {
    if python_ready("python_solver_in_its_own_units") {
        python_against_rust(
            "python-units",
            &[
                "region.top.units={length = 2.0, nu = 3.0}",
                "region.middle.units={length = 0.5, nu = 0.25}",
            ],
        );
    }
}

/// A failure of the Python solver reaches the coupler as an `Error` status (§5.5): it cannot
/// checkpoint, and the coupler fails the run with the solver's text.
#[test]
fn python_solver_reports_its_failure() {
    if !python_ready("python_solver_reports_its_failure") {
        return;
    }
    let out = out_dir("python-error");
    let flag = format!("top.binary={}", python_example().display());
    let o = coupler_run(
        &case("ns-ns-couette.toml"),
        &out,
        &["--region", &flag, "--checkpoint-every", "3"],
    );
    assert!(!o.status.success(), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("region `top` failed: region top: this solver cannot checkpoint"),
        "{}",
        show(&o)
    );
    assert_eq!(summary(&out)["status"], "failed");
}

/// Bad arguments or case: `error: ...` on stderr and exit code 2, before any channel (§1).
#[test]
fn python_solver_refuses_a_bad_case() {
    if !python_ready("python_solver_refuses_a_bad_case") {
        return;
    }
    let case = case("ns-ns-couette.toml");
    let case = case.to_string_lossy();
    for (args, says) in [
        (vec!["--region", "nowhere"], "nowhere"),
        (
            vec!["--region", "top", "--set", "region.top.ns.grid.nx=3"],
            "region.top.ns.grid",
        ),
    ] {
        let o = Command::new(python_example())
            .args(["--case", &case, "--run-id", "0"])
            .args(&args)
            .output()
            .expect("run the Python example");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", show(&o));
        assert!(
            err.starts_with("error:") && err.contains(says),
            "{args:?}: {}",
            show(&o)
        );
    }
}

/// A third-party solver carries keys of its own in the case and checks them itself: the
/// example under its own name with `couette = { label = "..." }` passes `coupler check`, which
/// shows the example's description of its region; a label that is not a string is refused by
/// the example's `validate`, and `coupler check` prints its error with the file and the full key.
#[test]
fn example_solver_checks_its_own_key() {
    let ex = example();
    let (head, middle, tail) = middle_region_parts();
    let dir = out_dir("example-own-key").with_extension("cases");
    std::fs::create_dir_all(&dir).expect("create case dir");
    let check = |file: &str, label: &str| {
        let path = dir.join(file);
        let own = format!(
            "binary = {:?}\ncouette = {{ label = {label} }}\n",
            ex.display().to_string()
        );
        std::fs::write(
            &path,
            format!("{head}name = \"middle\"\nsolver = \"couette-example\"\n{own}{middle}{tail}"),
        )
        .expect("write case");
        (
            coupler()
                .arg("check")
                .arg(&path)
                .output()
                .expect("coupler check"),
            path,
        )
    };
    let (o, _) = check("labelled.toml", "\"layer M\"");
    assert!(o.status.success(), "{}", show(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("analytic Couette layer M"),
        "{}",
        show(&o)
    );
    let (o, path) = check("bad-label.toml", "3");
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "{}: key `region[1] (middle).couette`",
            path.display()
        )) && err.contains("expected a string in `label`"),
        "{}",
        show(&o)
    );
}
