//! The bad-input corpus `cases/bad/` (see its README): every file is rejected by `coupler
//! check` and by `coupler run` with exit code 2 and its `# error:` line, before anything is
//! created or spawned, and without a file in shared memory.

use std::path::{Path, PathBuf};
use tests::*;

struct BadCase {
    path: PathBuf,
    error: String,
    args: Vec<String>,
}

fn corpus() -> Vec<BadCase> {
    let dir = case("bad");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("cases/bad")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("read");
            let header = |tag: &str| -> Vec<String> {
                text.lines()
                    .take_while(|l| l.starts_with('#'))
                    .filter_map(|l| l.strip_prefix(tag).map(|v| v.trim().to_string()))
                    .collect()
            };
            let error = header("# error:");
            assert_eq!(error.len(), 1, "{}: one `# error:` line", path.display());
            let mut args = Vec::new();
            for s in header("# set:") {
                args.extend(["--set".to_string(), s]);
            }
            for r in header("# region:") {
                args.extend(["--region".to_string(), r]);
            }
            BadCase {
                path,
                error: error[0].clone(),
                args,
            }
        })
        .collect()
}

/// iceoryx2 files (under /dev/shm and /tmp/iceoryx2) of runs whose id ends with the hex
/// digits the coupler with process id `pid` gives its run ids (session::new_run_id).
fn shm_files_of(pid: u32) -> Vec<PathBuf> {
    let suffix = format!("{:x}_", pid & 0xffff);
    let mut out = Vec::new();
    fn walk(d: &Path, suffix: &str, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(d) else {
            return;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(rest) = name.strip_prefix("td_") {
                if rest
                    .split('_')
                    .next()
                    .is_some_and(|id| format!("{id}_").ends_with(suffix))
                {
                    out.push(e.path());
                }
            } else if e.file_type().is_ok_and(|t| t.is_dir()) {
                walk(&e.path(), suffix, out);
            }
        }
    }
    for root in ["/dev/shm", "/tmp/iceoryx2"] {
        walk(Path::new(root), &suffix, &mut out);
    }
    out
}

#[test]
fn every_bad_case_is_rejected_with_its_line_before_anything_runs() {
    let cases = corpus();
    assert!(cases.len() >= 40, "the corpus has {} files", cases.len());
    let tmp = out_dir("bad-cases");
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let name = c.path.file_name().unwrap_or_default().to_string_lossy();
        for cmd in ["check", "run"] {
            let out = tmp.join(format!("run-{k}"));
            let mut command = tests::coupler();
            command.arg(cmd).arg(&c.path).args(&c.args);
            if cmd == "run" {
                command.arg("--out").arg(&out).arg("--quiet");
            }
            let child = command
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("coupler");
            let pid = child.id();
            let before = shm_files_of(pid);
            let o = child.wait_with_output().expect("coupler finishes");
            let text = show(&o);
            let stderr = String::from_utf8_lossy(&o.stderr);
            let mut why = Vec::new();
            if o.status.code() != Some(2) {
                why.push(format!("exit {:?}, not 2", o.status.code()));
            }
            if !stderr.contains(&c.error) {
                why.push(format!("no `{}` in the error", c.error));
            }
            if stderr.contains("panicked") || stderr.contains("backtrace") {
                why.push("a panic".into());
            }
            if out.exists() {
                why.push(format!("{} was created", out.display()));
            }
            let new: Vec<PathBuf> = shm_files_of(pid)
                .into_iter()
                .filter(|f| !before.contains(f))
                .collect();
            if !new.is_empty() {
                why.push(format!("shared memory files appeared: {new:?}"));
            }
            if !why.is_empty() {
                failures.push(format!("{name} ({cmd}): {}\n{text}", why.join("; ")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
