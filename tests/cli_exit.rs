//! The exit codes of the `firewatch` commands (README.md, "Exit codes"),
//! each on inputs whose outcome is certain: a bad mission (2), a fleet
//! whose followers all die so that the goal cannot be met (3), a mission
//! even the optimum cannot fill (4), SIGINT to a run that cannot end by
//! itself (130); and the `--out` folder: another run's files refused,
//! `--force` removing only those, `fleet.key` mode 0600, nothing left by a
//! refused or failed command.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

use crate::common::Kill;

fn firewatch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_firewatch"))
}

fn small() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/missions/gcs_small.toml"
    ))
    .unwrap()
}

/// The small mission (2 leaders, instances 0 and 1; 8 followers, 2..=9)
/// with every follower's vehicle dying at 1 s: no place can ever be
/// covered, so a run never ends by itself.
fn doomed() -> String {
    let faults: Vec<String> = (2..10).map(|i| format!("\"1:{i}:die\"")).collect();
    let text = small();
    let with = text.replace(
        "[fleet]\n",
        &format!("[fleet]\nfaults = [{}]\n", faults.join(", ")),
    );
    assert_ne!(with, text);
    with
}

/// The small mission with 3 followers for its 4 places.
fn short_of_followers() -> String {
    let text = small();
    let with = text.replace("\ncount = 8\n", "\ncount = 3\n");
    assert_ne!(with, text);
    with
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str], mission: &Path, out: &Path) -> Output {
    firewatch()
        .arg("run")
        .arg(mission)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn report(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

#[test]
fn a_bad_mission_exits_2_and_leaves_no_output_folder() {
    let dir = crate::common::scratch("cli-exit-bad");
    let bad = write(
        &dir,
        "bad.toml",
        &small().replace("sectors = 2", "sectors = 0"),
    );
    let out = dir.join("out");
    for cmd in ["run", "simulate", "plan"] {
        let o = firewatch()
            .arg(cmd)
            .arg(&bad)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("coalitions.sectors"),
            "{cmd}: {}",
            stderr(&o)
        );
        assert!(!out.exists(), "{cmd} made {}", out.display());
    }
    // A negative value reaches the range check (not clap's "unexpected
    // argument").
    let o = firewatch()
        .args(["plan", "--loss", "-0.1"])
        .arg(write(&dir, "ok.toml", &small()))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--loss must be in [0, 1), got -0.1"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn a_simulation_that_fails_leaves_no_empty_folder() {
    let dir = crate::common::scratch("cli-exit-sim-fails");
    let m = write(&dir, "m.toml", &small());
    let out = dir.join("out");
    let o = firewatch()
        .arg("simulate")
        .arg(&m)
        .args(["--faults", "10:99:die", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists(), "a failed simulate left {}", out.display());
}

#[test]
fn an_infeasible_mission_exits_4_with_plans_reason_before_anything_starts() {
    let dir = crate::common::scratch("cli-exit-infeasible");
    let m = write(&dir, "few.toml", &short_of_followers());
    let out = dir.join("out");
    let o = run(&[], &m, &out);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("1 of 4 places stay empty even in the optimum")
            && err.contains("3 followers for 4 places")
            && err.contains("--partial"),
        "{err}"
    );
    assert!(!out.exists(), "nothing started, nothing written");
    // A companion refuses it as well, before its autopilot link opens.
    let key = write(&dir, "fleet.key", &"ab".repeat(32));
    let o = firewatch()
        .args(["companion", "--autopilot", "tcpout:127.0.0.1:1"])
        .args(["--swarm", "udpout:127.0.0.1:1", "--instance", "0"])
        .arg("--mission")
        .arg(&m)
        .arg("--key")
        .arg(&key)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("places stay empty"), "{}", stderr(&o));
    // `plan` says the same after writing its analysis.
    let o = firewatch()
        .arg("plan")
        .arg(&m)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(out.join("plan.json").exists());
}

#[test]
fn a_bad_companion_endpoint_exits_2_naming_the_flag_and_the_forms() {
    let dir = crate::common::scratch("cli-exit-endpoint");
    let m = write(&dir, "m.toml", &small());
    let key = write(&dir, "fleet.key", &"ab".repeat(32));
    for (flag, value) in [("--autopilot", "bogus"), ("--swarm", "tcpout:127.0.0.1:1")] {
        let mut args = vec![
            ("--autopilot", "tcpout:127.0.0.1:1"),
            ("--swarm", "udpout:127.0.0.1:1"),
        ];
        args.retain(|(f, _)| *f != flag);
        args.push((flag, value));
        let o = firewatch()
            .arg("companion")
            .args(args.iter().flat_map(|(f, v)| [*f, *v]))
            .args(["--instance", "0", "--mission"])
            .arg(&m)
            .arg("--key")
            .arg(&key)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(&format!("{flag} {value}:")), "{err}");
        if flag == "--autopilot" {
            for form in ["udpin:", "udpout:", "tcpin:", "tcpout:", "serial:"] {
                assert!(err.contains(form), "{form} in {err}");
            }
        }
    }
}

#[test]
fn a_goal_that_cannot_be_met_exits_3_and_the_report_says_the_run_was_cut_short() {
    let dir = crate::common::scratch("cli-exit-goal");
    let m = write(&dir, "doomed.toml", &doomed());
    let out = dir.join("out");
    // A stale file of an earlier run: refused without --force, removed
    // with it.
    std::fs::create_dir_all(out.join("tlog")).unwrap();
    std::fs::write(out.join("tlog/99.tlog"), "old").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = run(&["--wall-limit", "3"], &m, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds another run's files (tlog)") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert!(
        out.join("tlog/99.tlog").exists(),
        "refused: nothing touched"
    );

    let o = run(&["--wall-limit", "3", "--force"], &m, &out);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("the wall-time limit of 3.0 s cut the mission short")
            && err.contains("goal not met"),
        "{err}"
    );
    let r = report(&out);
    assert_eq!(r["goal_met"], false);
    assert_eq!(r["end"], "wall_limit");
    assert_eq!(r["interrupted"], false);
    assert_eq!(r["goal"]["partial"], false);
    assert_eq!(r["goal"]["places"].as_array().unwrap().len(), 4);
    assert!(
        !out.join("tlog/99.tlog").exists(),
        "--force removed the old tlog"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(out.join("fleet.key"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600, "fleet.key is a secret");
    }
}

#[test]
fn sigint_ends_a_run_with_130_and_a_partial_report_that_says_so() {
    let dir = crate::common::scratch("cli-exit-sigint");
    let m = write(&dir, "doomed.toml", &doomed());
    let out = dir.join("out");
    let mut child = Kill(
        firewatch()
            .arg("run")
            .arg(&m)
            .arg("--out")
            .arg(&out)
            .args(["--wall-limit", "600"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // The first plain progress line (stderr is a pipe): the fleet flies.
    let mut err = BufReader::new(child.0.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "the run ended before a progress line: {seen}"
        );
        seen += &line;
        if line.starts_with("run: ") {
            break;
        }
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.0.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.0.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{seen}{rest}");
    assert!(
        rest.contains("interrupted after ") && rest.contains(" s of wall time"),
        "{rest}"
    );
    let r = report(&out);
    assert_eq!(r["interrupted"], true);
    assert_eq!(r["end"], "interrupted");
    assert_eq!(r["goal_met"], false);
    assert!(out.join("mission.geojson").exists() && out.join("coverage.svg").exists());
}

#[test]
fn out_is_refused_when_it_holds_a_runs_files_and_force_replaces_only_those() {
    let dir = crate::common::scratch("cli-exit-reuse");
    let m = write(&dir, "m.toml", &small());
    let out = dir.join("out");
    let plan = |extra: &[&str]| {
        firewatch()
            .arg("plan")
            .arg(&m)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    assert_eq!(plan(&[]).status.code(), Some(0));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("campaign.json"), "stale").unwrap();
    let before = std::fs::read(out.join("plan.json")).unwrap();
    let o = plan(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("campaign.json, plan.geojson, plan.json, plan.png, plan.svg"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(out.join("plan.json")).unwrap(), before);
    let o = plan(&["--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        !out.join("campaign.json").exists(),
        "another run's file removed"
    );
    assert!(out.join("plan.json").exists() && out.join("plan.png").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "temporary files left: {hidden:?}");
}

#[test]
fn every_help_states_the_exit_codes_and_completions_and_man_page_are_written() {
    for cmd in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["simulate", "--help"],
        vec!["companion", "--help"],
    ] {
        let o = firewatch().args(&cmd).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success());
        assert!(
            text.contains("Exit codes:") && text.contains("130") && text.contains("infeasible"),
            "{cmd:?}: {text}"
        );
    }
    let o = firewatch().args(["simulate", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("default all cores"), "{text}");
    let o = firewatch().args(["emulate", "--help"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("px4 (UDP"));

    let o = firewatch().args(["completions", "bash"]).output().unwrap();
    assert!(o.status.success());
    let script = String::from_utf8_lossy(&o.stdout);
    assert!(script.contains("_firewatch") && script.contains("--wall-limit"));
    let page = crate::common::scratch("cli-exit-man").join("firewatch.1");
    let o = firewatch()
        .args(["manpage", "--out"])
        .arg(&page)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&page).unwrap();
    assert!(
        text.contains(".TH firewatch 1") && text.contains("simulate"),
        "{text}"
    );
}

#[test]
fn a_sitl_launcher_refuses_an_infeasible_mission_with_exit_4_before_starting_anything() {
    let dir = crate::common::scratch("cli-exit-launcher");
    let m = write(&dir, "few.toml", &short_of_followers());
    // A PX4 tree whose px4 would leave a mark if it were ever started.
    let bin = dir.join("px4/build/px4_sitl_default/bin");
    std::fs::create_dir_all(&bin).unwrap();
    let mark = dir.join("started");
    let px4 = bin.join("px4");
    std::fs::write(
        &px4,
        format!("#!/bin/sh\ntouch '{}'\nexit 1\n", mark.display()),
    )
    .unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&px4, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let work = dir.join("work");
    let o = Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sitl/launch_px4.sh"))
        .arg(dir.join("px4"))
        .arg(&m)
        .arg("--work")
        .arg(&work)
        .env("FIREWATCH", env!("CARGO_BIN_EXE_firewatch"))
        .env("PYTHON", crate::common::python())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert_eq!(o.status.code(), Some(4), "{text}");
    assert!(
        text.contains("1 of 4 places stay empty even in the optimum")
            && text.contains("nothing started"),
        "{text}"
    );
    assert!(!mark.exists(), "a vehicle was started");
    assert!(!work.join("layout.tsv").exists());
}
